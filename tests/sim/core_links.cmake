# Checks which symbols a static library needs from elsewhere: fails when an undefined symbol of ARCHIVE matches
# FORBIDDEN (a regular expression over demangled names), or, with EXPECT_FOUND, when none does (the check's own
# control: it must see the symbols it is looking for in a library that does use them).
# cmake -DNM=<gcc-nm> -DARCHIVE=<lib.a> -DFORBIDDEN=<regex> [-DEXPECT_FOUND=ON] -P core_links.cmake
execute_process(COMMAND ${NM} -C --undefined-only ${ARCHIVE} OUTPUT_VARIABLE out ERROR_VARIABLE err
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed on ${ARCHIVE}: ${err}")
endif()
string(REGEX MATCHALL "[^\n]*(${FORBIDDEN})[^\n]*" hits "${out}")
list(LENGTH hits count)
string(REGEX MATCHALL "\n *U " all "${out}")
list(LENGTH all undefined)
if(undefined EQUAL 0)
  message(FATAL_ERROR "${ARCHIVE}: no undefined symbols listed at all: is ${NM} the right tool for its objects?")
endif()
if(EXPECT_FOUND)
  if(count EQUAL 0)
    message(FATAL_ERROR "${ARCHIVE}: expected undefined symbols matching '${FORBIDDEN}', found none")
  endif()
  message(STATUS "${ARCHIVE}: ${count} undefined symbols match '${FORBIDDEN}' (as expected)")
elseif(NOT count EQUAL 0)
  list(SUBLIST hits 0 5 first)
  string(REPLACE ";" "\n" first "${first}")
  message(FATAL_ERROR "${ARCHIVE}: ${count} undefined symbols match '${FORBIDDEN}', e.g.\n${first}")
else()
  message(STATUS "${ARCHIVE}: ${undefined} undefined symbols, none matching '${FORBIDDEN}'")
endif()
