# The include rules (cmake/ScanpaintIncludeRules.cmake) at work: a file compiled with core's include path
# cannot include a paint header, nor one with paint's a session header; the same paths compile what they may.
function(scanpaint_include_rule_check name target source expect)
  set(missing "${ARGN}")
  add_test(NAME include_rules.${name}
           COMMAND ${CMAKE_COMMAND} -D CXX=${CMAKE_CXX_COMPILER}
                   "-DINCLUDES=$<JOIN:$<TARGET_PROPERTY:${target},INCLUDE_DIRECTORIES>,|>"
                   -D SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/${source} -D EXPECT=${expect} -D MISSING=${missing}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check.cmake)
  set_tests_properties(include_rules.${name} PROPERTIES LABELS include_rules)
endfunction()
scanpaint_include_rule_check(core_includes_core scanpaint_core core_includes_core.cpp pass)
scanpaint_include_rule_check(core_includes_paint scanpaint_core core_includes_paint.cpp fail paint/canvas.h)
if(TARGET scanpaint_paint)
  scanpaint_include_rule_check(paint_includes_tracking scanpaint_paint paint_includes_tracking.cpp pass)
  if(TARGET scanpaint_session)
    scanpaint_include_rule_check(paint_includes_session scanpaint_paint paint_includes_session.cpp fail session/session.h)
  endif()
endif()
