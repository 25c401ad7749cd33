add_executable(scanpaint
  main.cpp
  progress_bar.cpp
  cmd_convert.cpp
  cmd_info.cpp)
target_link_libraries(scanpaint PRIVATE scanpaint::core scanpaint::io CLI11::CLI11 nlohmann_json::nlohmann_json)
scanpaint_target_defaults(scanpaint)
