# Include rules enforced by the build. No target has src/ on its include path: each one that uses scanpaint's
# modules gets its own tree, ${CMAKE_BINARY_DIR}/include/<target>/, holding a symbolic link <module> -> src/<module>
# for its own module (the folder under src/ that defines it) and for each module it may include: the modules it links
# (DEPS and PRIVATE_DEPS alike) and, through them, their public DEPS, transitively. A module's PRIVATE_DEPS
# are not passed on. So `#include "paint/canvas.h"` in core, or in a test runner that does not link paint, is
# "No such file" at compile time. tests/include_rules checks that it is.
#
# scanpaint_enforce_include_rules() runs once, deferred to the end of the top-level CMakeLists.txt
# (cmake/ScanpaintTargets.cmake), after every target and every target_link_libraries call exists (some are
# added late, e.g. render's projector).

# The module of a scanpaint_<module> library target (set by scanpaint_add_library), empty otherwise.
function(_scanpaint_module_of target out_var)
  get_target_property(module ${target} SCANPAINT_MODULE)
  if(NOT module)
    set(module "")
  endif()
  set(${out_var} "${module}" PARENT_SCOPE)
endfunction()

# The module whose headers a target may include as its own: a library's SCANPAINT_MODULE, else the module
# folder it is defined in (the `scanpaint` executable in src/cli owns "cli/..."), else none.
function(_scanpaint_own_module target out_var)
  _scanpaint_module_of(${target} module)
  if(NOT module)
    get_target_property(dir ${target} SOURCE_DIR)
    file(RELATIVE_PATH relative ${PROJECT_SOURCE_DIR}/src ${dir})
    if(NOT relative MATCHES "^\\.\\." AND relative MATCHES "^([a-z_]+)")
      set(module ${CMAKE_MATCH_1})
    endif()
  endif()
  set(${out_var} "${module}" PARENT_SCOPE)
endfunction()

# The real target named by a link item (an alias resolved), or empty for a plain library, a flag or a
# generator expression.
function(_scanpaint_link_target item out_var)
  set(result "")
  if(NOT item MATCHES "^\\$<" AND TARGET ${item})
    get_target_property(aliased ${item} ALIASED_TARGET)
    if(aliased)
      set(result ${aliased})
    else()
      set(result ${item})
    endif()
  endif()
  set(${out_var} "${result}" PARENT_SCOPE)
endfunction()

# Appends to the list `modules` (in the caller's scope) the modules `target` passes on to its users: itself
# when it is a module, and what its public link interface passes on, transitively. $<LINK_ONLY:...> entries
# (a static library's PRIVATE_DEPS) are not passed on. `seen` guards against revisits.
function(_scanpaint_public_modules target)
  if(target IN_LIST _scanpaint_seen)
    return()
  endif()
  list(APPEND _scanpaint_seen ${target})
  set(_scanpaint_seen ${_scanpaint_seen} PARENT_SCOPE)
  _scanpaint_module_of(${target} module)
  if(module)
    list(APPEND modules ${module})
  endif()
  get_target_property(imported ${target} IMPORTED)
  if(NOT imported)
    get_target_property(interface ${target} INTERFACE_LINK_LIBRARIES)
    if(interface)
      foreach(item IN LISTS interface)
        _scanpaint_link_target("${item}" dep)
        if(dep)
          _scanpaint_public_modules(${dep})
        endif()
      endforeach()
    endif()
  endif()
  set(modules ${modules} PARENT_SCOPE)
  set(_scanpaint_seen ${_scanpaint_seen} PARENT_SCOPE)
endfunction()

# Sets out_var to the modules `target` may include: its own, and what each target it links passes on.
function(scanpaint_allowed_modules target out_var)
  set(modules "")
  set(_scanpaint_seen "")
  _scanpaint_own_module(${target} own)
  if(own)
    list(APPEND modules ${own})
  endif()
  get_target_property(links ${target} LINK_LIBRARIES)
  if(links)
    foreach(item IN LISTS links)
      _scanpaint_link_target("${item}" dep)
      if(dep)
        _scanpaint_public_modules(${dep})
      endif()
    endforeach()
  endif()
  list(REMOVE_DUPLICATES modules)
  list(SORT modules)
  set(${out_var} ${modules} PARENT_SCOPE)
endfunction()

function(_scanpaint_targets_in dir out_var)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    _scanpaint_targets_in(${sub} more)
    list(APPEND targets ${more})
  endforeach()
  set(${out_var} ${targets} PARENT_SCOPE)
endfunction()

function(scanpaint_enforce_include_rules)
  set(root ${CMAKE_BINARY_DIR}/include)
  file(REMOVE_RECURSE ${root})  # a link removed from the rules must not linger
  _scanpaint_targets_in(${PROJECT_SOURCE_DIR} targets)
  foreach(target IN LISTS targets)
    get_target_property(type ${target} TYPE)
    if(NOT type MATCHES "^(STATIC_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|OBJECT_LIBRARY|EXECUTABLE)$")
      continue()
    endif()
    scanpaint_allowed_modules(${target} modules)
    if(NOT modules)
      continue()
    endif()
    set(tree ${root}/${target})
    file(MAKE_DIRECTORY ${tree})
    foreach(module IN LISTS modules)
      if(NOT IS_DIRECTORY ${PROJECT_SOURCE_DIR}/src/${module})
        message(FATAL_ERROR "include rules: ${target} names module ${module}, but src/${module} is no folder")
      endif()
      file(CREATE_LINK ${PROJECT_SOURCE_DIR}/src/${module} ${tree}/${module} SYMBOLIC)
    endforeach()
    target_include_directories(${target} PRIVATE ${tree})
    set_target_properties(${target} PROPERTIES SCANPAINT_INCLUDE_TREE ${tree} SCANPAINT_INCLUDE_MODULES "${modules}")
  endforeach()
endfunction()
