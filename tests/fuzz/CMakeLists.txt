# Fuzzing the parsers of untrusted input: the job spec, the sweep and the HTTP request head.
#   Replay (always, unit tier): the committed corpus through each target, built with the
#   project's compiler.
#   Fuzzing (opt-in): cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-14 -DPOREFLOW_FUZZ=ON
#   then tests/fuzz/run.sh build-fuzz SECONDS (libFuzzer with ASan, new inputs into the corpus).
foreach(target IN ITEMS job_spec sweep request_head)
  set(libs poreflow_experiment poreflow_io)
  if(target STREQUAL sweep OR target STREQUAL request_head)
    list(APPEND libs poreflow_api)
  endif()
  add_executable(replay_${target} replay_main.cpp fuzz_${target}.cpp)
  target_link_libraries(replay_${target} PRIVATE ${libs})
  add_test(NAME Fuzz.ReplayCorpus_${target}
           COMMAND replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  set_tests_properties(Fuzz.ReplayCorpus_${target} PROPERTIES LABELS unit TIMEOUT 120)
  if(POREFLOW_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(fuzz_${target} PRIVATE ${libs})
  endif()
endforeach()
