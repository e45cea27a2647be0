# Physics validation tests. Each: poreflow_test(NAME validation|long validation/FILE.cpp)
include(${CMAKE_CURRENT_LIST_DIR}/impact.cmake OPTIONAL)
include(${CMAKE_CURRENT_LIST_DIR}/bulk.cmake OPTIONAL)
