# SPDX-License-Identifier: BSD-3-Clause
# `import tsm`: the library as a Python extension module (pybind11), built into
# build/python/ and installed under the prefix where the interpreter looks:
# lib/python3.X/dist-packages on Debian (/usr/local/lib/python3.11/dist-packages for
# the default prefix), site-packages elsewhere; TSM_PYTHON_INSTALL_DIR overrides it.
pybind11_add_module(tsm_python NO_EXTRAS tsm_module.cpp)
set_target_properties(tsm_python PROPERTIES OUTPUT_NAME tsm LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(tsm_python PRIVATE tsm)
target_compile_definitions(tsm_python PRIVATE TSM_VERSION="${PROJECT_VERSION}")
execute_process(
  COMMAND ${PYTHON_EXECUTABLE} -c
          "import sys; v = sys.version_info; d = 'dist-packages' if any(p.endswith('dist-packages') for p in sys.path) else 'site-packages'; print(f'lib/python{v[0]}.{v[1]}/{d}')"
  OUTPUT_VARIABLE tsm_python_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
set(TSM_PYTHON_INSTALL_DIR ${tsm_python_dir} CACHE STRING "where the Python module is installed, under the prefix")
# With a shared libtsm, the installed module finds it in the prefix's library folder.
if(BUILD_SHARED_LIBS)
  file(RELATIVE_PATH tsm_python_to_lib /prefix/${TSM_PYTHON_INSTALL_DIR} /prefix/${CMAKE_INSTALL_LIBDIR})
  set_target_properties(tsm_python PROPERTIES INSTALL_RPATH "$ORIGIN/${tsm_python_to_lib}")
endif()
install(TARGETS tsm_python LIBRARY DESTINATION ${TSM_PYTHON_INSTALL_DIR})
