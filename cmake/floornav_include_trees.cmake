# Per-target include trees: the build's enforcement of the module arrows.
#
# There is no shared `-I src` root. Every target built from src/ (and the arrow checks) gets its
# own folder ${CMAKE_BINARY_DIR}/include/<target>/floornav/ holding symbolic links to the header
# entries it may include, and only that folder on its include path:
#
# - the entries of every floornav module it links, directly or through PUBLIC links of those
#   modules (a PRIVATE link, `$<LINK_ONLY:...>`, gives no headers to the module's users);
# - the folder of its own module when it sits in a module folder (tests, testing helpers and
#   executables beside a module), unless that folder is shared by modules declared file by file.
#
# A module's entries are its folder (`camera`, `app/web`) or, for modules sharing a folder, its
# header files one by one (`core/geometry.h` in core, `core/image_io.h` in core_io). So
# `#include "floornav/nav/navigator.h"` in camera fails with "No such file or directory".
# The trees are written at the end of the configure step, when every target and link is known.

# floornav_declare_headers(<target> <folder> [<header>...]): <folder> relative to src/floornav.
function(floornav_declare_headers target folder)
  if(ARGN)
    set(entries "")
    foreach(header IN LISTS ARGN)
      list(APPEND entries ${folder}/${header})
    endforeach()
  else()
    set(entries ${folder})
    set_property(GLOBAL APPEND PROPERTY FLOORNAV_MODULE_FOLDERS ${folder})
  endif()
  set_property(TARGET ${target} PROPERTY FLOORNAV_HEADERS ${entries})
endfunction()

# The header entries of the floornav modules `target` links, following public links.
function(_floornav_linked_headers target out)
  get_target_property(queue ${target} LINK_LIBRARIES)
  if(NOT queue)
    set(queue "")
  endif()
  set(visited "")
  set(entries "")
  while(queue)
    list(POP_FRONT queue item)
    # Skip private-only links and the directory markers CMake adds around links made elsewhere.
    if(item MATCHES "^\\$<LINK_ONLY:" OR item MATCHES "^::@" OR NOT TARGET ${item})
      continue()
    endif()
    get_target_property(aliased ${item} ALIASED_TARGET)
    if(aliased)
      set(item ${aliased})
    endif()
    get_target_property(imported ${item} IMPORTED)
    if(imported OR item IN_LIST visited)
      continue()
    endif()
    list(APPEND visited ${item})
    get_property(headers TARGET ${item} PROPERTY FLOORNAV_HEADERS)
    list(APPEND entries ${headers})
    get_target_property(links ${item} INTERFACE_LINK_LIBRARIES)
    if(links)
      list(APPEND queue ${links})
    endif()
  endwhile()
  set(${out} ${entries} PARENT_SCOPE)
endfunction()

function(_floornav_targets_below dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(subdir IN LISTS subdirs)
    _floornav_targets_below(${subdir} more)
    list(APPEND targets ${more})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

function(_floornav_write_include_tree target)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY" OR type STREQUAL "UTILITY")
    return()
  endif()
  get_property(module_folders GLOBAL PROPERTY FLOORNAV_MODULE_FOLDERS)
  get_property(own TARGET ${target} PROPERTY FLOORNAV_HEADERS)
  _floornav_linked_headers(${target} entries)
  list(APPEND entries ${own})
  get_target_property(source_dir ${target} SOURCE_DIR)
  file(RELATIVE_PATH folder ${PROJECT_SOURCE_DIR}/src/floornav ${source_dir})
  if(folder IN_LIST module_folders)
    list(APPEND entries ${folder})
  endif()
  list(REMOVE_DUPLICATES entries)

  set(tree ${CMAKE_BINARY_DIR}/include/${target})
  foreach(entry IN LISTS entries)
    # An entry inside a linked folder is already there (app/web inside app).
    set(covered FALSE)
    foreach(other IN LISTS entries)
      string(FIND "${entry}" "${other}/" at)
      if(at EQUAL 0)
        set(covered TRUE)
      endif()
    endforeach()
    if(covered)
      continue()
    endif()
    get_filename_component(parent ${tree}/floornav/${entry} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/src/floornav/${entry} ${tree}/floornav/${entry} SYMBOLIC)
  endforeach()
  file(MAKE_DIRECTORY ${tree}/floornav)
  set_property(TARGET ${target} APPEND PROPERTY INCLUDE_DIRECTORIES ${tree})
endfunction()

function(floornav_write_include_trees)
  file(REMOVE_RECURSE ${CMAKE_BINARY_DIR}/include)
  _floornav_targets_below(${PROJECT_SOURCE_DIR} targets)
  foreach(target IN LISTS targets)
    _floornav_write_include_tree(${target})
  endforeach()
endfunction()

cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL floornav_write_include_trees)
