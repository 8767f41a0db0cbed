# The Python module `handtrack` (pybind11 from Debian; docs/embedding.md):
# build/python/handtrack/ is importable with PYTHONPATH=build/python, and is
# installed to <prefix>/lib/python3/dist-packages/handtrack/.
include(GNUInstallDirs)
if(HANDTRACK_SANITIZE OR HANDTRACK_FUZZ)
  # python3 is not built with the sanitizers the module would need.
  message(STATUS "sanitized build: no Python module")
  return()
endif()
# Debian's interpreter (the one its python3-numpy is for), not another one
# earlier on PATH.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: no Python module (apt-get install pybind11-dev)")
  return()
endif()
pybind11_add_module(handtrack_python MODULE bindings.cc)
target_link_libraries(handtrack_python PRIVATE handtrack_track handtrack_io
                                               handtrack_render)
target_compile_options(handtrack_python PRIVATE ${HANDTRACK_WARNINGS})
set(HANDTRACK_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/handtrack)
set_target_properties(handtrack_python PROPERTIES
  OUTPUT_NAME _handtrack
  LIBRARY_OUTPUT_DIRECTORY ${HANDTRACK_PYTHON_DIR})
configure_file(handtrack/__init__.py ${HANDTRACK_PYTHON_DIR}/__init__.py COPYONLY)
install(TARGETS handtrack_python
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/handtrack)
install(FILES handtrack/__init__.py
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/handtrack)
set(HANDTRACK_HAVE_PYTHON ON PARENT_SCOPE)
