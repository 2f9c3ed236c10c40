# The Python module landsight._landsight (pybind11), built by scikit-build-core from
# pyproject.toml: `pip install .` at the repository root.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(_landsight MODULE
  src/module.cpp
  src/arrays.cpp
  src/stages.cpp
  src/flow.cpp
  src/model.cpp
)
target_link_libraries(_landsight PRIVATE landsight_core landsight_presets)
target_compile_definitions(_landsight PRIVATE LANDSIGHT_VERSION="${PROJECT_VERSION}")
landsight_set_warnings(_landsight)
install(TARGETS _landsight LIBRARY DESTINATION landsight)
