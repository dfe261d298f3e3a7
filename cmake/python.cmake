# The Python module sensorcl._sensorcl (python/src, nanobind), linked against
# the static library, and what `pip install .` puts beside it in the package
# (scikit-build-core installs the component "python" only): the module, its
# type stubs, the command line and the model importer under sensorcl/bin/.
# pyproject.toml turns this on; a plain CMake build can too:
#   cmake -B build-py -DSENSORCL_BUILD_PYTHON=ON \
#         -Dnanobind_DIR=$(python -m nanobind --cmake_dir)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT nanobind_DIR)
  execute_process(COMMAND ${Python_EXECUTABLE} -m nanobind --cmake_dir
                  OUTPUT_VARIABLE nanobind_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
find_package(nanobind CONFIG REQUIRED)

file(GLOB SENSORCL_PYTHON_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/src/*.cpp)
nanobind_add_module(_sensorcl NB_STATIC ${SENSORCL_PYTHON_SOURCES})
target_compile_options(_sensorcl PRIVATE ${SENSORCL_WARNINGS})
target_link_libraries(_sensorcl PRIVATE sensorcl_static)
target_include_directories(_sensorcl PRIVATE ${PROJECT_SOURCE_DIR})
# The module in the build tree is a package with the pure-Python part:
# PYTHONPATH=build-py/python works without installing.
set(SENSORCL_PYTHON_TREE ${PROJECT_BINARY_DIR}/python/sensorcl)
set_target_properties(_sensorcl PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SENSORCL_PYTHON_TREE})
file(MAKE_DIRECTORY ${SENSORCL_PYTHON_TREE})
file(GLOB SENSORCL_PYTHON_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/sensorcl/*)
foreach(file ${SENSORCL_PYTHON_FILES})
  get_filename_component(name ${file} NAME)
  file(CREATE_LINK ${file} ${SENSORCL_PYTHON_TREE}/${name} SYMBOLIC)
endforeach()

nanobind_add_stub(_sensorcl_stub MODULE sensorcl._sensorcl OUTPUT ${SENSORCL_PYTHON_TREE}/_sensorcl.pyi
                  PYTHON_PATH ${PROJECT_BINARY_DIR}/python DEPENDS _sensorcl)

install(TARGETS _sensorcl LIBRARY DESTINATION sensorcl COMPONENT python)
install(FILES ${SENSORCL_PYTHON_TREE}/_sensorcl.pyi DESTINATION sensorcl COMPONENT python)
install(TARGETS sensorcl-cli sensorcl-import RUNTIME DESTINATION sensorcl/bin COMPONENT python)
