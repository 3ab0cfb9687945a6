# The Python bindings of the host API (docs/host-api.md): the package build/python/vpsim
# (__init__.py and the pybind11 module _vpsim), importable with PYTHONPATH=build/python.
# Built for the python3 on PATH (the one the tests and the README's set-up use).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)
set(VPSIM_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/vpsim)
pybind11_add_module(_vpsim NO_EXTRAS ${CMAKE_CURRENT_SOURCE_DIR}/bindings.cpp)  # NO_EXTRAS: no LTO (GCC 12 LTO warns falsely)
target_link_libraries(_vpsim PRIVATE vpsim_vli)
set_target_properties(_vpsim PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${VPSIM_PYTHON_DIR})
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/vpsim/__init__.py ${VPSIM_PYTHON_DIR}/__init__.py
               COPYONLY)

# pytest (label python): the bindings' tests and the README's example. Under CI=true a
# missing numpy or pytest, or a module that does not import, fails (no skip).
add_test(NAME python_bindings
         COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                 ${CMAKE_CURRENT_SOURCE_DIR}/tests
         WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(python_bindings PROPERTIES LABELS python
                     ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;VPSIM_SOURCE_ROOT=${VPSIM_SOURCE_ROOT};VPSIM_BINARY_DIR=${CMAKE_BINARY_DIR}")
