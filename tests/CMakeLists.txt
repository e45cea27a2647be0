# Test tiers, by ctest label:
#   unit        analytic per-kernel and per-component tests (seconds)
#   validation  physics against analytic results and independent integration (under a minute each)
#   long        opt-in long physics validation, not part of CI: ctest -L long
# The CI command (deploy/test.sh) runs everything but "long".
find_package(GTest REQUIRED)
include(GoogleTest)

# poreflow_test(NAME LABEL SOURCES...): one test executable per unit, listed explicitly.
function(poreflow_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE poreflow_core GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    POREFLOW_BINARY="$<TARGET_FILE:poreflow>"
    POREFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # A hang fails CI instead of stalling it: each test's limit by tier, several times its time.
  set(timeout_unit 120)
  set(timeout_validation 900)
  set(timeout_long 14400)
  if(POREFLOW_TSAN OR POREFLOW_SANITIZE)  # a sanitizer build runs the same code 5-20x slower
    set(timeout_unit 900)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} TIMEOUT ${timeout_${label}} DISCOVERY_TIMEOUT 60)
endfunction()

poreflow_test(test_material unit unit/test_material.cpp)
poreflow_test(test_contact_law unit unit/test_contact_law.cpp)
poreflow_test(test_pair_batch unit unit/test_pair_batch.cpp)
poreflow_test(test_neighbour_list unit unit/test_neighbour_list.cpp)
poreflow_test(test_simulation unit unit/test_simulation.cpp)
poreflow_test(test_thread_pool unit unit/test_thread_pool.cpp)
poreflow_test(test_checkpoint unit unit/test_checkpoint.cpp)
poreflow_test(test_contact_state unit unit/test_contact_state.cpp)
poreflow_test(test_scene unit unit/test_scene.cpp)
poreflow_test(test_cli unit unit/test_cli.cpp)
poreflow_test(test_bench_cases unit unit/test_bench_cases.cpp)
poreflow_test(test_clog_statistics unit unit/test_clog_statistics.cpp)
poreflow_test(test_json_input unit unit/test_json_input.cpp)
poreflow_test(test_radix_sort unit unit/test_radix_sort.cpp)
poreflow_test(test_fill_cache unit unit/test_fill_cache.cpp)
target_link_libraries(test_cli PRIVATE poreflow_jobdir)
target_link_libraries(test_fill_cache PRIVATE poreflow_jobdir)
target_link_libraries(test_scene PRIVATE poreflow_io)
target_link_libraries(test_json_input PRIVATE poreflow_io)
target_link_libraries(test_clog_statistics PRIVATE poreflow_stats)
target_link_libraries(test_radix_sort PRIVATE poreflow_stats)
target_link_libraries(test_bench_cases PRIVATE poreflow_bench)
add_dependencies(test_cli poreflow)

# Validation tests (tests/validation/): added below by their authors, label "validation" or "long".
if(NOT POREFLOW_UNIT_TIER_ONLY)
  include(${CMAKE_CURRENT_SOURCE_DIR}/validation/tests.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/integration/tests.cmake)
  # The physics against committed references (tests/regression/physics_reference.json).
  poreflow_test(test_physics_reference validation regression/test_physics_reference.cpp)
  target_link_libraries(test_physics_reference PRIVATE poreflow_bench)
endif()

# The porous frame (engine/frame/, CGAL).
poreflow_test(test_frame_geometry unit unit/test_frame_geometry.cpp)
target_link_libraries(test_frame_geometry PRIVATE poreflow_frame)
poreflow_test(test_frame_contact unit unit/test_frame_contact.cpp)
target_link_libraries(test_frame_contact PRIVATE poreflow_frame)

# The experiment (engine/experiment/): the job spec and its schema, the result document; the
# end-to-end job is a validation test (tests/validation/tests.cmake).
poreflow_test(test_job_spec unit unit/test_job_spec.cpp)
target_link_libraries(test_job_spec PRIVATE poreflow_experiment)
poreflow_test(test_result_document unit unit/test_result_document.cpp)
target_link_libraries(test_result_document PRIVATE poreflow_experiment)

# The layers of engine/ (engine/CMakeLists.txt): no include crosses them the wrong way.
add_test(NAME Layering.EngineIncludesFollowTheLayers
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering/test_layers.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(Layering.EngineIncludesFollowTheLayers PROPERTIES LABELS unit TIMEOUT 60)

# Every tracked C++ source is as clang-format makes it under .clang-format (the check is a
# property of the tree, not of the build: once, not again under the sanitizers).
if(NOT POREFLOW_SANITIZE AND NOT POREFLOW_TSAN)
  add_test(NAME Format.TheTreeIsFormatted COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/format/check_format.sh)
  set_tests_properties(Format.TheTreeIsFormatted PROPERTIES LABELS unit TIMEOUT 120)
endif()

# schema/openapi.yaml is valid OpenAPI and describes exactly the routes `poreflowd --routes`
# prints (tests/web/openapi.check.mjs; npm ci in tests/web first, as for the page's tests).
find_program(POREFLOW_NODE node)
if(POREFLOW_NODE)
  add_test(NAME Api.OpenApiMatchesRoutes COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/web/openapi_check.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(Api.OpenApiMatchesRoutes PROPERTIES LABELS unit TIMEOUT 60)
else()
  message(WARNING "node not found: Api.OpenApiMatchesRoutes (tests/web/openapi_check.sh) is not registered")
endif()

# The orchestrator's store and queue on real SQLite files.
poreflow_test(test_queue unit unit/test_queue.cpp)
target_link_libraries(test_queue PRIVATE poreflow_api)
# Every transition belongs to its attempt: stale attempts, lease expiry, two workers.
poreflow_test(test_queue_attempts unit unit/test_queue_attempts.cpp)
target_link_libraries(test_queue_attempts PRIVATE poreflow_api)

# The phase diagram's pooled clog statistics and the Eq. 2 fit (engine/stats).
poreflow_test(test_diagram_stats unit unit/test_diagram_stats.cpp)
target_link_libraries(test_diagram_stats PRIVATE poreflow_stats)
# Which jobs the diagram and the Froude plot pool, on a real SQLite file.
poreflow_test(test_vocabulary unit unit/test_vocabulary.cpp)
target_link_libraries(test_vocabulary PRIVATE poreflow_api)
poreflow_test(test_phase_diagram unit unit/test_phase_diagram.cpp)
target_link_libraries(test_phase_diagram PRIVATE poreflow_api)

# The daemon's threads in one process (queue, workers, HTTP server), for the sanitizer builds.
poreflow_test(test_service_threads unit unit/test_service_threads.cpp)
target_link_libraries(test_service_threads PRIVATE poreflow_api)
add_subdirectory(fuzz)

# The JSON Schema validator against the official test suite (Debian's json-schema-test-suite).
poreflow_test(test_json_schema_suite unit unit/test_json_schema_suite.cpp)
target_link_libraries(test_json_schema_suite PRIVATE poreflow_experiment)

# The validator choice, measured (built only where libvalijson-dev is installed).
find_path(VALIJSON_INCLUDE_DIR valijson/validator.hpp)
if(VALIJSON_INCLUDE_DIR)
  add_executable(validator_compare bench/validator_compare.cpp)
  target_include_directories(validator_compare PRIVATE ${VALIJSON_INCLUDE_DIR})
  target_link_libraries(validator_compare PRIVATE poreflow_experiment)
  # g++ 12's -Wrestrict false positive inside valijson's json_pointer.hpp (not this code).
  target_compile_options(validator_compare PRIVATE -Wno-restrict)
endif()
