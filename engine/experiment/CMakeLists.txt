file(READ ${PROJECT_SOURCE_DIR}/schema/job.schema.json POREFLOW_JOB_SCHEMA)
file(READ ${PROJECT_SOURCE_DIR}/schema/result.schema.json POREFLOW_RESULT_SCHEMA)
configure_file(Schemas.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/ExperimentSchemas.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/schema/job.schema.json
             ${PROJECT_SOURCE_DIR}/schema/result.schema.json)

# The engine's sources as one hash: a kept fill is used only by the engine that settled it.
file(GLOB_RECURSE POREFLOW_ENGINE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/engine/*.cpp
     ${PROJECT_SOURCE_DIR}/engine/*.hpp ${PROJECT_SOURCE_DIR}/engine/*.in)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/EngineSourceHash.cpp
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/EngineSourceHash.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/EngineSourceHash.cmake
  DEPENDS ${POREFLOW_ENGINE_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/EngineSourceHash.cmake
  COMMENT "Hashing the engine's sources")

# The paper's experiment for one job: builds the frame, fills and settles the bed, releases it,
# measures the flow and writes the result document.
add_library(poreflow_experiment STATIC
  Experiment.cpp
  JobRunner.cpp
  JobSetup.cpp
  JobSpec.cpp
  JobState.cpp
  JsonSchema.cpp
  Measurements.cpp
  OrificeProfile.cpp
  ResultDocument.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/ExperimentSchemas.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/EngineSourceHash.cpp
)
target_link_libraries(poreflow_experiment PUBLIC poreflow_core poreflow_io poreflow_stats poreflow_frame)
# The version lives in one place, the top CMakeLists' project(VERSION).
target_compile_definitions(poreflow_experiment PRIVATE POREFLOW_VERSION="${PROJECT_VERSION}")
target_compile_options(poreflow_experiment PRIVATE -fno-math-errno)
