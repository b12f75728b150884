#pragma once
/// @file
/// The nonsingular terminal term sig(ξ) of the sliding surface, paper eq. (13), with a C¹ blend near zero.

namespace funnelfc::control {

/// sig(ξ) = |ξ|^γ·sign ξ for |ξ| ≥ ε, and l1·ξ + l2·ξ·|ξ| below ε, with
/// l1 = (2−γ)·ε^(γ−1), l2 = (γ−1)·ε^(γ−2): value and slope are continuous at ε and the slope stays finite
/// at ξ = 0, where the paper's |ξ|^(γ−1) would be singular.
class TerminalFunction {
 public:
  /// @param gamma exponent γ, 0 < γ < 1;  @param epsilon blend radius ε > 0.
  void configure(float gamma, float epsilon);

  /// sig(ξ) and sig′(ξ) together (one pow).
  struct Sample {
    float value;  ///< sig(ξ)
    float slope;  ///< sig′(ξ) = d sig / dξ, always finite and > 0
  };
  [[nodiscard]] Sample evaluate(float xi) const;
  [[nodiscard]] float value(float xi) const { return evaluate(xi).value; }
  [[nodiscard]] float slope(float xi) const { return evaluate(xi).slope; }

 private:
  float gamma_ = 0.5F;
  float epsilon_ = 0.01F;
  float l1_ = 0.0F;
  float l2_ = 0.0F;
};

}  // namespace funnelfc::control
