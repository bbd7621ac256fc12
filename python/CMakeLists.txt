# The Python package `covernet` (docs/python.md): the extension covernet._covernet
# (pybind11) over covernet::trajset, covernet::eval, covernet::data and covernet::raster,
# and the pure-Python layer that gives it Python names and the devkit's shapes. The package is assembled in
# <build>/python/covernet, so that PYTHONPATH=<build>/python imports it; the `python`
# install component puts it into the interpreter's dist-packages (scripts/install-python),
# or into a wheel's staging folder (`pip install .`: python/build_backend/covernet_build.py).

pybind11_add_module(_covernet MODULE bindings.cpp bindings_nuscenes.cpp bindings_raster.cpp bindings_predict.cpp
                    bindings_eval.cpp)
target_link_libraries(_covernet PRIVATE covernet::trajset covernet::eval covernet::predict covernet::data covernet::raster)
set_target_properties(_covernet PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/covernet)

# The module libraries are static; a shared object can take them in only when they are
# position-independent. Set it here, on the libraries the extension links and what they
# stand on, and nowhere else (the CLI links the same archives, which costs it nothing).
function(covernet_python_make_pic target)
  get_target_property(aliased ${target} ALIASED_TARGET)
  if(aliased)
    set(target ${aliased})
  endif()
  get_property(done GLOBAL PROPERTY covernet_python_pic_${target})
  if(done)
    return()
  endif()
  set_property(GLOBAL PROPERTY covernet_python_pic_${target} TRUE)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  get_target_property(deps ${target} LINK_LIBRARIES)
  foreach(dep IN LISTS deps)
    if(dep MATCHES "^covernet::" AND TARGET ${dep})
      covernet_python_make_pic(${dep})
    endif()
  endforeach()
endfunction()
covernet_python_make_pic(covernet::trajset)
covernet_python_make_pic(covernet::eval)
covernet_python_make_pic(covernet::data)
covernet_python_make_pic(covernet::raster)

set(covernet_python_files
    __init__.py trajset.py metrics.py nuscenes.py raster.py physics.py torch.py
    __init__.pyi trajset.pyi metrics.pyi nuscenes.pyi raster.pyi physics.pyi torch.pyi py.typed
    devkit/__init__.py devkit/helper.py devkit/input_representation.py
    devkit/data_classes.py devkit/physics.py devkit/metrics.py
    devkit/__init__.pyi devkit/helper.pyi devkit/input_representation.pyi
    devkit/data_classes.pyi devkit/physics.pyi devkit/metrics.pyi)
foreach(file IN LISTS covernet_python_files)
  configure_file(covernet/${file} ${CMAKE_CURRENT_BINARY_DIR}/covernet/${file} COPYONLY)
endforeach()

# /usr/local/lib/python3.11/dist-packages by default: where Debian's /usr/bin/python3
# looks for locally installed packages.
set(COVERNET_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where the package is installed, relative to CMAKE_INSTALL_PREFIX (or absolute)")
install(TARGETS _covernet LIBRARY DESTINATION ${COVERNET_PYTHON_INSTALL_DIR}/covernet COMPONENT python)
foreach(file IN LISTS covernet_python_files)
  get_filename_component(subdir ${file} DIRECTORY)  # "" or "devkit"
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/covernet/${file}
          DESTINATION ${COVERNET_PYTHON_INSTALL_DIR}/covernet/${subdir} COMPONENT python)
endforeach()

# tests/python: pytest on the assembled package, with the CLI to compare against and this
# build folder, which test_wheel.py reuses to build a wheel with the pip backend in seconds.
if(COVERNET_BUILD_TESTS)
  add_test(NAME python_pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python_pytest PROPERTIES
    TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1;COVERNET_CLI=$<TARGET_FILE:covernet>;COVERNET_BUILD_DIR=${PROJECT_BINARY_DIR}")
endif()
