scanpaint_add_test(cli SOURCES info_convert_test.cpp command_line_test.cpp
  DEPS scanpaint::io nlohmann_json::nlohmann_json)
add_dependencies(test_cli scanpaint)
