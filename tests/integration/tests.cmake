# Integration tests of poreflowd (label "validation": a real daemon, real jobs; tens of seconds).
# poreflowd end to end: a real daemon process, real HTTP on loopback, a real SQLite file.
poreflow_test(test_daemon validation integration/test_daemon.cpp)
target_link_libraries(test_daemon PRIVATE poreflow_store poreflow_experiment PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(test_daemon PRIVATE POREFLOWD_BINARY="$<TARGET_FILE:poreflowd>"
                           POREFLOW_WEB_DIR="${PROJECT_SOURCE_DIR}/web" POREFLOW_SCHEMA_DIR="${PROJECT_SOURCE_DIR}/schema")
target_include_directories(test_daemon PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_daemon poreflowd poreflow)

# poreflowd against hostile clients: bad bytes, odd framings, held connections, cross-site.
poreflow_test(test_daemon_hostile validation integration/test_daemon_hostile.cpp)
target_link_libraries(test_daemon_hostile PRIVATE poreflow_store PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(test_daemon_hostile PRIVATE POREFLOWD_BINARY="$<TARGET_FILE:poreflowd>")
target_include_directories(test_daemon_hostile PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_daemon_hostile poreflowd)

# poreflowd under concurrent clients while its worker simulates.
poreflow_test(test_daemon_load validation integration/test_daemon_load.cpp)
target_link_libraries(test_daemon_load PRIVATE poreflow_store PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(test_daemon_load PRIVATE POREFLOWD_BINARY="$<TARGET_FILE:poreflowd>")
target_include_directories(test_daemon_load PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_daemon_load poreflowd)

# The page (web/) in headless Chromium, driven by playwright-core, against a real poreflowd
# (tests/web/run.sh; deploy/test.sh installs chromium and runs npm ci in tests/web first).
find_program(POREFLOW_NODE node)
if(POREFLOW_NODE)
  add_test(NAME Web.PageAgainstARealDaemon
           COMMAND ${PROJECT_SOURCE_DIR}/tests/web/run.sh $<TARGET_FILE:poreflowd> ${PROJECT_BINARY_DIR}/web-artifacts)
  set_tests_properties(Web.PageAgainstARealDaemon PROPERTIES LABELS "validation;web" TIMEOUT 900)
else()
  message(WARNING "node not found: the page's tests (tests/web) are not registered")
endif()
