include(GNUInstallDirs)

# covernet_library(NAME SOURCES ... DEPS ...): a module library covernet_<NAME>.
# In the build tree it is covernet::<NAME> (an alias); installed, the exported package
# (covernet_install below, docs/library.md) offers it under the same name. Every
# module library is recorded in the global property COVERNET_LIBRARIES, which the install
# section reads once all modules are added.
function(covernet_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(covernet_${name} STATIC ${ARG_SOURCES})
  target_include_directories(covernet_${name} PUBLIC
    $<BUILD_INTERFACE:${COVERNET_INCLUDE_ROOT}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(covernet_${name} PUBLIC ${ARG_DEPS})
  set_target_properties(covernet_${name} PROPERTIES EXPORT_NAME ${name})
  add_library(covernet::${name} ALIAS covernet_${name})
  set_property(GLOBAL APPEND PROPERTY COVERNET_LIBRARIES ${name})
endfunction()

# covernet_test(MODULE SOURCES ... DEPS ...): one GoogleTest binary per module,
# registered with CTest test by test. COVERNET_SHARED_DATA points the tests at
# ../shared/data (tests that need it skip with a message when it is absent).
function(covernet_test module)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  set(target ${module}_test)
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}"
    COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# covernet_install(): the install rules of the C++ library (docs/library.md), called by the
# top level once every module is added. Component `library`: each module library
# (COVERNET_LIBRARIES, less the CLI's own cli_commands) as lib/libcovernet_<module>.a, its
# public headers as include/covernet/<module>/ (detail/ folders are left out unless an
# installed header includes one), the exported CMake package lib/cmake/covernet/
# (covernet::<module>, find_dependency for what the built modules link) and
# lib/pkgconfig/covernet.pc. Component `cli`: bin/covernet.
function(covernet_install)
  include(CMakePackageConfigHelpers)
  set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/covernet)

  get_property(modules GLOBAL PROPERTY COVERNET_LIBRARIES)
  # The CLI's commands are the executable's internals, not a library for others.
  list(REMOVE_ITEM modules cli_commands)

  # What each module links: other modules (for the pkg-config link order) and external
  # packages (for find_dependency). A module needs Torch when it or a module it links does.
  set(torch_items ${TORCH_LIBRARIES})
  set(needs "")
  set(opencv_components "")
  foreach(module IN LISTS modules)
    get_target_property(links covernet_${module} LINK_LIBRARIES)
    if(NOT links)
      set(links "")
    endif()
    set(module_deps_${module} "")
    set(module_torch_${module} FALSE)
    foreach(item IN LISTS links)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" item "${item}")
      if(item MATCHES "^covernet(::|_)(.+)$")
        set(dep ${CMAKE_MATCH_2})
        if(NOT dep IN_LIST modules)
          message(WARNING "covernet_install: covernet_${module} links covernet_${dep}, which is not installed")
        endif()
        list(APPEND module_deps_${module} ${dep})
      elseif(item STREQUAL "nlohmann_json::nlohmann_json")
        list(APPEND needs nlohmann_json)
      elseif(item STREQUAL "OpenMP::OpenMP_CXX")
        list(APPEND needs OpenMP)
      elseif(item STREQUAL "Threads::Threads")
        list(APPEND needs Threads)
      elseif(item STREQUAL "ZLIB::ZLIB")
        list(APPEND needs ZLIB)
      elseif(item STREQUAL "PkgConfig::CAIRO")
        list(APPEND needs cairo)
      elseif(item STREQUAL "CLI11::CLI11")
        list(APPEND needs CLI11)
      elseif(item MATCHES "^opencv_([a-z0-9_]+)$")
        list(APPEND needs OpenCV)
        list(APPEND opencv_components ${CMAKE_MATCH_1})
      elseif(torch_items AND item IN_LIST torch_items)
        list(APPEND needs Torch)
        set(module_torch_${module} TRUE)
      else()
        message(WARNING "covernet_install: covernet_${module} links '${item}', which the installed "
                        "package does not know how to find: add it to covernet_install (cmake/covernet.cmake)")
      endif()
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES needs)
  list(REMOVE_DUPLICATES opencv_components)

  # Link order for pkg-config (a module before what it links; placed here deps first, then
  # reversed) and which modules need Torch through what they link.
  set(order "")
  set(remaining ${modules})
  while(remaining)
    set(placed FALSE)
    foreach(module IN LISTS remaining)
      set(ready TRUE)
      foreach(dep IN LISTS module_deps_${module})
        if(dep IN_LIST modules AND NOT dep IN_LIST order)
          set(ready FALSE)
        endif()
      endforeach()
      if(ready)
        foreach(dep IN LISTS module_deps_${module})
          if(module_torch_${dep})
            set(module_torch_${module} TRUE)
          endif()
        endforeach()
        list(APPEND order ${module})
        list(REMOVE_ITEM remaining ${module})
        set(placed TRUE)
      endif()
    endforeach()
    if(NOT placed)
      message(FATAL_ERROR "covernet_install: the modules ${remaining} link each other in a cycle")
    endif()
  endwhile()
  list(REVERSE order)
  set(pc_modules "")
  set(pc_libs "")
  foreach(module IN LISTS order)
    if(NOT module_torch_${module})
      list(APPEND pc_modules ${module})
      string(APPEND pc_libs " -lcovernet_${module}")
    endif()
  endforeach()

  # Headers: every module's public headers; a detail/ folder only when an installed header
  # includes from it (then its whole folder, and so on until nothing new is included).
  set(detail_dirs "")
  set(to_scan "")
  foreach(module IN LISTS modules)
    file(GLOB_RECURSE headers RELATIVE ${COVERNET_INCLUDE_ROOT} ${COVERNET_INCLUDE_ROOT}/covernet/${module}/*.hpp)
    foreach(header IN LISTS headers)
      if(NOT header MATCHES "/detail/")
        list(APPEND to_scan ${header})
      endif()
    endforeach()
  endforeach()
  while(to_scan)
    list(POP_FRONT to_scan header)
    file(STRINGS ${COVERNET_INCLUDE_ROOT}/${header} includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"covernet/")
    foreach(line IN LISTS includes)
      if(NOT line MATCHES "\"covernet/([a-z0-9_]+)/([^\"]+)\"")
        continue()
      endif()
      set(included_module ${CMAKE_MATCH_1})
      set(included ${CMAKE_MATCH_2})
      if(NOT included_module IN_LIST modules)
        message(WARNING "covernet_install: ${header} includes covernet/${included_module}/${included}, "
                        "a module that is not installed")
      elseif(included MATCHES "^(.*/)?detail/" AND NOT "${included_module}/${CMAKE_MATCH_1}detail" IN_LIST detail_dirs)
        set(detail_dir "${included_module}/${CMAKE_MATCH_1}detail")
        message(STATUS "covernet: ${header} includes a detail header: installing covernet/${detail_dir}/ too")
        list(APPEND detail_dirs ${detail_dir})
        file(GLOB detail_headers RELATIVE ${COVERNET_INCLUDE_ROOT} ${COVERNET_INCLUDE_ROOT}/covernet/${detail_dir}/*.hpp)
        list(APPEND to_scan ${detail_headers})
      endif()
    endforeach()
  endwhile()
  foreach(module IN LISTS modules)
    install(DIRECTORY ${COVERNET_INCLUDE_ROOT}/covernet/${module}/
            DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/covernet/${module}
            COMPONENT library
            FILES_MATCHING PATTERN "*.hpp" PATTERN "detail" EXCLUDE)
  endforeach()
  foreach(detail_dir IN LISTS detail_dirs)
    install(DIRECTORY ${COVERNET_INCLUDE_ROOT}/covernet/${detail_dir}/
            DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/covernet/${detail_dir}
            COMPONENT library
            FILES_MATCHING PATTERN "*.hpp")
  endforeach()

  # libtorch: model/ and train/ link ${TORCH_LIBRARIES} (imported targets, and absolute
  # paths such as libc10.so) and add ${TORCH_INCLUDE_DIRS}. Installed, those paths would be
  # this machine's; the installed targets link covernet::torch instead, an interface target
  # that covernetConfig.cmake makes from what find_dependency(Torch) finds on the
  # consumer's machine. The build tree keeps what it had.
  foreach(module IN LISTS modules)
    if(NOT torch_items)
      break()
    endif()
    foreach(property INTERFACE_LINK_LIBRARIES INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
      get_target_property(values covernet_${module} ${property})
      if(NOT values)
        continue()
      endif()
      set(rewritten "")
      set(changed FALSE)
      foreach(value IN LISTS values)
        if((property STREQUAL "INTERFACE_LINK_LIBRARIES" AND value IN_LIST torch_items)
           OR (NOT property STREQUAL "INTERFACE_LINK_LIBRARIES" AND value IN_LIST TORCH_INCLUDE_DIRS))
          list(APPEND rewritten "$<BUILD_INTERFACE:${value}>")
          set(changed TRUE)
        else()
          list(APPEND rewritten "${value}")
        endif()
      endforeach()
      if(changed AND property STREQUAL "INTERFACE_LINK_LIBRARIES")
        list(APPEND rewritten "$<INSTALL_INTERFACE:covernet::torch>")
      endif()
      if(changed)
        set_property(TARGET covernet_${module} PROPERTY ${property} "${rewritten}")
      endif()
    endforeach()
  endforeach()

  # Libraries and the exported package. Archives of a sanitizer build need the sanitizer
  # runtime in whatever links them: the installed targets say so.
  set(targets "")
  foreach(module IN LISTS modules)
    list(APPEND targets covernet_${module})
    if(COVERNET_SANITIZE)
      set_property(TARGET covernet_${module} APPEND PROPERTY
        INTERFACE_LINK_OPTIONS $<INSTALL_INTERFACE:-fsanitize=address,undefined>)
    endif()
  endforeach()
  install(TARGETS ${targets} EXPORT covernetTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT library)
  install(EXPORT covernetTargets NAMESPACE covernet:: FILE covernetTargets.cmake
          DESTINATION ${config_dir} COMPONENT library)

  # Variables of cmake/covernetConfig.cmake.in: the modules and a find_dependency for each
  # package that they link.
  set(COVERNET_INSTALLED_MODULES ${modules})
  list(JOIN modules " " COVERNET_INSTALLED_MODULES_TEXT)
  list(JOIN opencv_components " " opencv_components_text)
  set(find_nlohmann_json "find_dependency(nlohmann_json 3.10)")
  set(find_Threads "find_dependency(Threads)")
  set(find_OpenMP "find_dependency(OpenMP COMPONENTS CXX)")
  set(find_ZLIB "find_dependency(ZLIB)")
  set(find_OpenCV "find_dependency(OpenCV COMPONENTS ${opencv_components_text})")
  set(find_CLI11 "find_dependency(CLI11)")
  # cairo has no CMake package: pkg-config finds it, as in covernet's build; GLOBAL makes
  # the imported target visible to every directory of the consumer.
  set(find_cairo [=[
if(NOT TARGET PkgConfig::CAIRO)
  find_dependency(PkgConfig)
  pkg_check_modules(CAIRO QUIET IMPORTED_TARGET GLOBAL cairo)
  if(NOT CAIRO_FOUND)
    set(covernet_NOT_FOUND_MESSAGE "covernet needs cairo, found through pkg-config (Debian: libcairo2-dev)")
    set(covernet_FOUND FALSE)
    return()
  endif()
endif()]=])
  # model/ and train/ (and what links them) were built with libtorch: covernet::torch is
  # what they link, made from this machine's libtorch.
  set(find_Torch [=[
find_dependency(Torch)
if(NOT TARGET covernet::torch)
  add_library(covernet::torch INTERFACE IMPORTED)
  set_target_properties(covernet::torch PROPERTIES
    INTERFACE_LINK_LIBRARIES "${TORCH_LIBRARIES}"
    INTERFACE_INCLUDE_DIRECTORIES "${TORCH_INCLUDE_DIRS}")
endif()]=])
  set(COVERNET_FIND_DEPENDENCIES "")
  foreach(need nlohmann_json Threads OpenMP ZLIB OpenCV CLI11 cairo Torch)
    if(need IN_LIST needs)
      string(APPEND COVERNET_FIND_DEPENDENCIES "${find_${need}}\n")
    endif()
  endforeach()
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/covernetConfig.cmake.in
    ${PROJECT_BINARY_DIR}/covernetConfig.cmake INSTALL_DESTINATION ${config_dir})
  # 0.x: a minor version may break the interface, so only the same minor matches.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/covernetConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/covernetConfig.cmake ${PROJECT_BINARY_DIR}/covernetConfigVersion.cmake
          DESTINATION ${config_dir} COMPONENT library)

  # pkg-config: the torch-free modules (libtorch ships no .pc file). The archives are
  # static, so what they link is in Requires.private / Libs.private: `pkg-config --static`.
  # Relocatable: the prefix is found from the .pc file's own folder.
  if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}" OR IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
    set(COVERNET_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  else()
    file(RELATIVE_PATH up /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
    string(REGEX REPLACE "/$" "" up "${up}")
    set(COVERNET_PC_PREFIX "\${pcfiledir}/${up}")
  endif()
  set(COVERNET_PC_LIBS "-L\${libdir}${pc_libs}")
  set(requires "")
  if("nlohmann_json" IN_LIST needs)
    list(APPEND requires "nlohmann_json >= 3.10")  # the public headers include <nlohmann/json.hpp>
  endif()
  set(requires_private "")
  set(libs_private "")
  foreach(module IN LISTS pc_modules)
    get_target_property(links covernet_${module} LINK_LIBRARIES)
    foreach(item IN LISTS links)
      if(item MATCHES "opencv_")
        list(APPEND requires_private opencv4)
      elseif(item STREQUAL "ZLIB::ZLIB")
        list(APPEND requires_private zlib)
      elseif(item STREQUAL "PkgConfig::CAIRO")
        list(APPEND requires_private cairo)
      elseif(item STREQUAL "OpenMP::OpenMP_CXX")
        list(APPEND libs_private ${OpenMP_CXX_FLAGS})
      elseif(item STREQUAL "Threads::Threads")
        list(APPEND libs_private -pthread)
      endif()
    endforeach()
  endforeach()
  if(COVERNET_SANITIZE)
    list(APPEND libs_private -fsanitize=address,undefined)
  endif()
  foreach(list_name requires requires_private libs_private)
    list(REMOVE_DUPLICATES ${list_name})
  endforeach()
  list(JOIN requires ", " COVERNET_PC_REQUIRES)
  list(JOIN requires_private ", " COVERNET_PC_REQUIRES_PRIVATE)
  list(JOIN libs_private " " COVERNET_PC_LIBS_PRIVATE)
  list(JOIN pc_modules " " COVERNET_PC_MODULES)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/covernet.pc.in ${PROJECT_BINARY_DIR}/covernet.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/covernet.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT library)

  # The command line program.
  if(TARGET covernet)
    install(TARGETS covernet RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
  endif()

  list(JOIN modules " " modules_text)
  list(JOIN needs " " needs_text)
  message(STATUS "covernet: installs covernet::{${modules_text}} (needs ${needs_text}); covernet.pc: ${COVERNET_PC_MODULES}")
endfunction()
