scanpaint_add_test(atlas
  SOURCES
    atlas_cli_test.cpp
    atlas_test.cpp
    atlas_validity.cpp
    bake_test.cpp
  DEPS scanpaint::atlas scanpaint::io)
if(TARGET scanpaint)
  add_dependencies(test_atlas scanpaint)
endif()
