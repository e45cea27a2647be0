file(READ ${PROJECT_SOURCE_DIR}/schema/scene.schema.json POREFLOW_SCENE_SCHEMA)
configure_file(SceneSchema.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/SceneSchema.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schema/scene.schema.json)

add_library(poreflow_io STATIC
  JsonInput.cpp
  ModelSwitchesJson.cpp
  Scene.cpp
  SceneRunner.cpp
  VtkWriter.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/SceneSchema.cpp
)
target_link_libraries(poreflow_io PUBLIC poreflow_core nlohmann_json::nlohmann_json)
