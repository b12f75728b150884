/// @file
/// The image's powf (see funnelfc/app/fast_powf.hpp): linked into every image as an object, so it takes the place
/// of newlib's. The control code is unchanged; it calls std::pow as on the host. Outside the fast domain it
/// defers to newlib's fdlibm core, __ieee754_powf (the errno wrapper is not needed: nothing reads errno).

#include "funnelfc/app/fast_powf.hpp"

extern "C" float __ieee754_powf(float x, float y);  // newlib libm, e_powf.c

extern "C" float powf(float x, float y) { return funnelfc::app::fastPowf<&__ieee754_powf>(x, y); }
