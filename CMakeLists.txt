cmake_minimum_required(VERSION 3.18)
project(agonist VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(AGONIST_BUILD_PYTHON "Build the Python module agonist._core (nanobind)" OFF)
option(AGONIST_BUILD_TESTS "Build the GoogleTest suite" OFF)
option(AGONIST_BUILD_BENCH "Build the C++ benchmarks" OFF)
option(AGONIST_BUILD_EXAMPLES "Build the C++ examples" OFF)
option(AGONIST_BUILD_MODEL "Build the model layer and control tree on Pinocchio (agonist::model)" ON)

# The cmeel prefix of the Python in use: where the cmeel-eigen and pin wheels keep their headers,
# libraries and CMake configs. Added to CMAKE_PREFIX_PATH for the packages found there.
function(agonist_add_cmeel_prefix)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
    OUTPUT_VARIABLE prefix
    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  set(CMAKE_PREFIX_PATH ${CMAKE_PREFIX_PATH} "${prefix}" PARENT_SCOPE)
endfunction()

# MuJoCo's C API from the `mujoco` wheel of the Python in use (its headers and libmujoco): the
# imported target agonist_mujoco and AGONIST_MUJOCO_DIR, the wheel's directory. REQUIRED stops
# the configuration when the wheel is missing.
function(agonist_find_mujoco mode)
  if(TARGET agonist_mujoco)
    return()
  endif()
  find_package(Python 3.9 COMPONENTS Interpreter)
  set(directory "")
  if(Python_Interpreter_FOUND)
    execute_process(
      COMMAND "${Python_EXECUTABLE}" -c "import mujoco, os; print(os.path.dirname(mujoco.__file__))"
      OUTPUT_VARIABLE directory OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  endif()
  set(library "")
  if(directory)
    file(GLOB library "${directory}/libmujoco.so*")
  endif()
  if(NOT library OR NOT EXISTS "${directory}/include/mujoco/mujoco.h")
    if(mode STREQUAL "REQUIRED")
      message(FATAL_ERROR "agonist: the `mujoco` wheel (with its C headers and libmujoco) is not installed for "
                          "${Python_EXECUTABLE}; pip install the version pyproject.toml names")
    endif()
    return()
  endif()
  list(GET library 0 library)
  message(STATUS "agonist: MuJoCo C API ${library}")
  add_library(agonist_mujoco SHARED IMPORTED GLOBAL)
  set_target_properties(agonist_mujoco PROPERTIES
    IMPORTED_LOCATION "${library}"
    INTERFACE_INCLUDE_DIRECTORIES "${directory}/include")
  set(AGONIST_MUJOCO_DIR "${directory}" CACHE INTERNAL "the mujoco wheel's directory")
endfunction()

# Eigen 3.4: an installed one if CMake finds it, else the cmeel-eigen wheel of the Python in use.
find_package(Eigen3 3.4 QUIET NO_MODULE)
if(NOT Eigen3_FOUND)
  agonist_add_cmeel_prefix()
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
endif()

# agonist::core: the header-only core on Eigen (agonist::agonist is its older name in this tree).
add_library(agonist INTERFACE)
add_library(agonist::core ALIAS agonist)
add_library(agonist::agonist ALIAS agonist)
set_target_properties(agonist PROPERTIES EXPORT_NAME core)
target_include_directories(agonist INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(agonist INTERFACE Eigen3::Eigen)
target_compile_features(agonist INTERFACE cxx_std_17)

# The model layer: Pinocchio C++ behind an Eigen-only interface. An installed Pinocchio if CMake
# finds one, else the one the `pin` wheel ships under its cmeel prefix (which also provides
# Pinocchio's own dependencies).
if(AGONIST_BUILD_MODEL OR AGONIST_BUILD_PYTHON)
  find_package(pinocchio QUIET)
  if(NOT pinocchio_FOUND)
    agonist_add_cmeel_prefix()
    find_package(pinocchio REQUIRED)
  endif()
  message(STATUS "agonist: model layer on Pinocchio ${pinocchio_VERSION}")
  add_library(agonist_model STATIC src/arm/robot_model.cpp src/arm/compositions.cpp)
  add_library(agonist::model ALIAS agonist_model)
  set_target_properties(agonist_model PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME model)
  target_link_libraries(agonist_model PUBLIC agonist::agonist PRIVATE pinocchio::pinocchio_default
                        pinocchio::pinocchio_parsers)
  target_compile_definitions(agonist_model PUBLIC AGONIST_PINOCCHIO_VERSION="${pinocchio_VERSION}")
endif()

if(AGONIST_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
    OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE)
  find_package(nanobind CONFIG REQUIRED)
  # src/bindings/ mirrors include/agonist/: one file per header (its arm/ and planning/ too), the
  # module's entry in module.cpp; mujoco_loop.cpp is agonist._sim's.
  file(GLOB_RECURSE AGONIST_BINDINGS CONFIGURE_DEPENDS src/bindings/*.cpp)
  list(REMOVE_ITEM AGONIST_BINDINGS "${CMAKE_CURRENT_SOURCE_DIR}/src/bindings/mujoco_loop.cpp")
  # NOMINSIZE: the tick runs in this module, so it is built for speed (-O3), not size (-Os).
  nanobind_add_module(_core NB_STATIC NOMINSIZE ${AGONIST_BINDINGS})
  target_include_directories(_core PRIVATE src/bindings)
  # Compiled as two unity files of nine bindings each (one per core of a 2-core machine): every
  # file instantiates the same nanobind and Eigen templates, so one pass over them instead of
  # eighteen took a cold build of the module from 179 s to 55 s.
  set_target_properties(_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 9)
  target_link_libraries(_core PRIVATE agonist::agonist agonist::model)
  # Pinocchio's libraries are the `pin` wheel's, next to this package in site-packages.
  set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib")
  install(TARGETS _core LIBRARY DESTINATION agonist)
  # agonist._sim: the compiled simulation loop, on the MuJoCo C API of the `mujoco` wheel (loaded
  # once in the process: the very libmujoco the mujoco package uses, found next to this package).
  agonist_find_mujoco(REQUIRED)
  nanobind_add_module(_sim NB_STATIC NOMINSIZE src/mujoco_loop/loop.cpp src/mujoco_loop/environments.cpp
                    src/bindings/mujoco_loop.cpp)
  target_include_directories(_sim PRIVATE src/mujoco_loop)
  target_link_libraries(_sim PRIVATE agonist::agonist agonist::model agonist_mujoco)
  set_target_properties(_sim PROPERTIES INSTALL_RPATH "$ORIGIN/../mujoco;$ORIGIN/../cmeel.prefix/lib")
  install(TARGETS _sim LIBRARY DESTINATION agonist)
  # The revision that results name (summary.json): read from git when the package is built.
  execute_process(COMMAND git rev-parse HEAD WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
                  OUTPUT_VARIABLE AGONIST_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
                  OUTPUT_VARIABLE AGONIST_GIT_CHANGES OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT AGONIST_GIT_REVISION)
    set(AGONIST_GIT_REVISION "unknown")
  elseif(AGONIST_GIT_CHANGES)
    string(APPEND AGONIST_GIT_REVISION "-dirty")
  endif()
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/_build_info.py"
       "\"\"\"Written when the package was built.\"\"\"\n\nGIT_REVISION = \"${AGONIST_GIT_REVISION}\"\nPINOCCHIO_VERSION = \"${pinocchio_VERSION}\"\n")
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/_build_info.py" DESTINATION agonist)
endif()

set(AGONIST_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)

# The clone's folders reach the C++ tests and the benchmark through tests/cpp/source_paths.cpp
# alone: a compiler cache then shares every other object between clones in different folders.
set_source_files_properties(tests/cpp/source_paths.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON COMPILE_DEFINITIONS
  "AGONIST_VECTORS_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/tests/vectors\";AGONIST_MODELS_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/src/agonist/arm/models\"")

if(AGONIST_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(agonist_tests
    tests/cpp/test_profile.cpp
    tests/cpp/test_bands.cpp
    tests/cpp/test_fic.cpp
    tests/cpp/test_fic_bound.cpp
    tests/cpp/test_fic_continuous.cpp
    tests/cpp/test_governor.cpp
    tests/cpp/test_sampled_data.cpp
    tests/cpp/test_pose.cpp
    tests/cpp/test_impedance.cpp
    tests/cpp/test_vectors.cpp
    tests/cpp/test_composition.cpp
    tests/cpp/test_cartesian_impedance.cpp
    tests/cpp/test_haptic.cpp
    tests/cpp/test_posture.cpp
    tests/cpp/test_tree.cpp
    tests/cpp/test_output_stage.cpp
    tests/cpp/test_joint_limit_barrier.cpp
    tests/cpp/test_zones.cpp
    tests/cpp/test_hand_guiding.cpp
    tests/cpp/test_validation.cpp
    tests/cpp/test_moved_headers.cpp
    tests/cpp/source_paths.cpp)
  target_link_libraries(agonist_tests PRIVATE agonist::agonist agonist::model GTest::gtest GTest::gtest_main)
  target_compile_options(agonist_tests PRIVATE ${AGONIST_WARNINGS})
  # Two unity files, as for the bindings: the test files instantiate the same core templates.
  set_target_properties(agonist_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 10)
  add_executable(agonist_allocation_tests tests/cpp/test_allocation.cpp tests/cpp/test_random_states.cpp
    tests/cpp/source_paths.cpp)
  target_link_libraries(agonist_allocation_tests PRIVATE agonist::agonist agonist::model GTest::gtest GTest::gtest_main)
  # The counting operator new of this test pairs malloc with free on purpose.
  target_compile_options(agonist_allocation_tests PRIVATE ${AGONIST_WARNINGS} -Wno-mismatched-new-delete)
  include(GoogleTest)
  gtest_discover_tests(agonist_tests)
  gtest_discover_tests(agonist_allocation_tests)
endif()

if(AGONIST_BUILD_BENCH)
  add_executable(bench_core bench/bench_core.cpp)
  target_link_libraries(bench_core PRIVATE agonist::agonist)
  target_compile_options(bench_core PRIVATE -O3)
  # The whole C++ tick against the Pinocchio work it needs (the bench calls Pinocchio directly).
  add_executable(bench_tick bench/bench_tick.cpp tests/cpp/source_paths.cpp)
  target_include_directories(bench_tick PRIVATE tests/cpp)
  target_link_libraries(bench_tick PRIVATE agonist::agonist agonist::model pinocchio::pinocchio_default
                        pinocchio::pinocchio_parsers)
  target_compile_options(bench_tick PRIVATE -O3)
  # The tick's tail at a 1 kHz loop's pace, beside a spin of the same length (the machine's jitter).
  add_executable(bench_tail bench/bench_tail.cpp tests/cpp/source_paths.cpp)
  target_include_directories(bench_tail PRIVATE tests/cpp)
  target_link_libraries(bench_tail PRIVATE agonist::agonist agonist::model)
  target_compile_options(bench_tail PRIVATE -O3 ${AGONIST_WARNINGS})
  # ctest runs each C++ benchmark once with --smoke (a few iterations), so that none can rot.
  if(AGONIST_BUILD_TESTS)
    foreach(bench bench_core bench_tick bench_tail)
      add_test(NAME ${bench}.smoke COMMAND ${bench} --smoke)
    endforeach()
  endif()
endif()

# The examples ladder (examples/README.md): examples/NN_name.cpp builds <build>/examples/NN_name.
if(AGONIST_BUILD_EXAMPLES)
  function(agonist_add_example name)
    add_executable(example_${name} examples/${name}.cpp)
    set_target_properties(example_${name} PROPERTIES OUTPUT_NAME ${name}
                          RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/examples")
    target_link_libraries(example_${name} PRIVATE ${ARGN})
    target_compile_options(example_${name} PRIVATE ${AGONIST_WARNINGS})
    target_compile_definitions(example_${name} PRIVATE
      AGONIST_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/src/agonist/arm/models")
    # ctest runs each rung that needs no input (about a second in all); scripts/examples.sh
    # also compares every rung with its Python twin.
    if(AGONIST_BUILD_TESTS AND NOT name MATCHES "^07_")
      add_test(NAME example.${name} COMMAND example_${name})
    endif()
  endfunction()

  agonist_add_example(01_profile agonist::core)
  agonist_add_example(02_fic_axis agonist::core)
  agonist_add_example(05_force_feedback agonist::core)
  if(TARGET agonist_model)
    agonist_add_example(04_nullspace_projection agonist::model)
    # The simulated rungs step MuJoCo through the C API of the `mujoco` wheel: the very library
    # the Python examples step, so both languages integrate the same physics.
    agonist_find_mujoco(OPTIONAL)
    if(TARGET agonist_mujoco)
      foreach(name 03_arm_superposition 06_faults 07_figure8_replay)
        agonist_add_example(${name} agonist::model agonist_mujoco)
        set_target_properties(example_${name} PROPERTIES BUILD_RPATH "${AGONIST_MUJOCO_DIR}")
      endforeach()
    else()
      message(STATUS "agonist: the simulated examples are not built (no `mujoco` wheel with its C headers)")
    endif()
  endif()
endif()

# The installable C++ package: find_package(agonist) gives agonist::core (headers, Eigen) and,
# when the model layer is built, agonist::model (Pinocchio), plus the bundled MJCF models in
# agonist_MODELS_DIR. Every rule belongs to the component `cpp`; inside the wheel build
# (scikit-build) the rules are left out of the default install, so the wheel holds the Python
# package only, and `cmake --install <tree> --component cpp --prefix <dir>` installs the C++
# package from the same tree.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(AGONIST_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/agonist")
set(AGONIST_INSTALL_MODELSDIR "${CMAKE_INSTALL_DATADIR}/agonist/models")
if(SKBUILD)
  set(AGONIST_CPP_INSTALL COMPONENT cpp EXCLUDE_FROM_ALL)
else()
  set(AGONIST_CPP_INSTALL COMPONENT cpp)
endif()
set(AGONIST_EXPORTED_TARGETS agonist)
set(AGONIST_WITH_MODEL OFF)
if(TARGET agonist_model)
  list(APPEND AGONIST_EXPORTED_TARGETS agonist_model)
  set(AGONIST_WITH_MODEL ON)
endif()
install(TARGETS ${AGONIST_EXPORTED_TARGETS} EXPORT agonistTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} ${AGONIST_CPP_INSTALL}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/agonist DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} ${AGONIST_CPP_INSTALL})
install(DIRECTORY src/agonist/arm/models/ DESTINATION ${AGONIST_INSTALL_MODELSDIR} ${AGONIST_CPP_INSTALL}
        FILES_MATCHING PATTERN "*.xml")
install(EXPORT agonistTargets NAMESPACE agonist:: DESTINATION ${AGONIST_INSTALL_CMAKEDIR} ${AGONIST_CPP_INSTALL})
configure_package_config_file(cmake/agonist-config.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/agonist-config.cmake"
                              INSTALL_DESTINATION ${AGONIST_INSTALL_CMAKEDIR}
                              PATH_VARS AGONIST_INSTALL_MODELSDIR)
# 0.y.z: a minor release may break the interface, so only the same major.minor is compatible.
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/agonist-config-version.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/agonist-config.cmake" "${CMAKE_CURRENT_BINARY_DIR}/agonist-config-version.cmake"
        DESTINATION ${AGONIST_INSTALL_CMAKEDIR} ${AGONIST_CPP_INSTALL})
