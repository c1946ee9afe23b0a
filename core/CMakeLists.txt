cmake_minimum_required(VERSION 3.18...3.31)

project(blcore VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Global settings
# ---------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The geometric predicates must not be contracted into FMAs: results must be
# bit-identical to the reference evaluation order. Applies to every source in
# this directory (blcore, tests, the Python module).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-ffp-contract=off)
endif()

# ---------------------------------------------------------------------------
# Options
# ---------------------------------------------------------------------------
if(DEFINED SKBUILD)
  set(_blcore_python_default ON)
else()
  set(_blcore_python_default OFF)
endif()

option(BLCORE_PYTHON "Build the nanobind Python extension breakline._core" ${_blcore_python_default})
option(BLCORE_BUILD_TESTS "Build the C++ tests in core/tests and register them with CTest" OFF)
option(BLCORE_SANITIZE "Build blcore and tests with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(BLCORE_WERROR "Treat compiler warnings as errors" OFF)

message(STATUS "blcore: CMAKE_BUILD_TYPE   = ${CMAKE_BUILD_TYPE}")
message(STATUS "blcore: CMAKE_CXX_COMPILER = ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
message(STATUS "blcore: SKBUILD            = ${SKBUILD}")
message(STATUS "blcore: BLCORE_PYTHON      = ${BLCORE_PYTHON}")
message(STATUS "blcore: BLCORE_BUILD_TESTS = ${BLCORE_BUILD_TESTS}")
message(STATUS "blcore: BLCORE_SANITIZE    = ${BLCORE_SANITIZE}")
message(STATUS "blcore: BLCORE_WERROR      = ${BLCORE_WERROR}")

if(BLCORE_SANITIZE AND BLCORE_PYTHON)
  message(FATAL_ERROR "BLCORE_SANITIZE is meant for the C++ test build; "
                      "configure it with -DBLCORE_PYTHON=OFF")
endif()

# Warning flags, applied per target (not globally, so third-party code such
# as nanobind's own library is not affected).
set(BLCORE_WARNING_FLAGS)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  list(APPEND BLCORE_WARNING_FLAGS -Wall -Wextra -Wpedantic)
  if(BLCORE_WERROR)
    list(APPEND BLCORE_WARNING_FLAGS -Werror)
  endif()
elseif(MSVC)
  list(APPEND BLCORE_WARNING_FLAGS /W4)
  if(BLCORE_WERROR)
    list(APPEND BLCORE_WARNING_FLAGS /WX)
  endif()
endif()

set(BLCORE_SANITIZE_FLAGS)
if(BLCORE_SANITIZE)
  set(BLCORE_SANITIZE_FLAGS
      -fsanitize=address,undefined
      -fno-sanitize-recover=all
      -fno-omit-frame-pointer)
endif()

# ---------------------------------------------------------------------------
# Core library
# ---------------------------------------------------------------------------
# core/src and its subfolders (core/src/chew: Chew's divide-and-conquer engine).
file(GLOB_RECURSE BLCORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
file(GLOB_RECURSE BLCORE_PRIVATE_HEADERS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.hpp")
file(GLOB_RECURSE BLCORE_HEADERS CONFIGURE_DEPENDS
     "${CMAKE_CURRENT_SOURCE_DIR}/include/*.hpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/include/*.h")
list(LENGTH BLCORE_SOURCES _n_sources)
message(STATUS "blcore: ${_n_sources} source file(s) in core/src and its subfolders")
if(_n_sources EQUAL 0)
  message(FATAL_ERROR "no sources found in ${CMAKE_CURRENT_SOURCE_DIR}/src")
endif()

add_library(blcore STATIC ${BLCORE_SOURCES} ${BLCORE_HEADERS} ${BLCORE_PRIVATE_HEADERS})
target_include_directories(blcore
  PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
  PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_compile_features(blcore PUBLIC cxx_std_20)
target_compile_options(blcore PRIVATE ${BLCORE_WARNING_FLAGS})
# Hidden symbols: the library is linked into the Python module (and the
# tests) statically, and nothing outside calls it by name. With default
# visibility every call between its translation units went through the PLT
# and could not be inlined (semantic interposition).
set_target_properties(blcore PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
if(BLCORE_SANITIZE)
  # PUBLIC so every consumer (the tests) is compiled and linked the same way.
  target_compile_options(blcore PUBLIC ${BLCORE_SANITIZE_FLAGS})
  target_link_options(blcore PUBLIC ${BLCORE_SANITIZE_FLAGS})
endif()

# ---------------------------------------------------------------------------
# Python extension: breakline._core
# ---------------------------------------------------------------------------
if(BLCORE_PYTHON)
  find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)

  if(NOT nanobind_DIR)
    execute_process(
      COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
      OUTPUT_STRIP_TRAILING_WHITESPACE
      OUTPUT_VARIABLE _nanobind_cmake_dir
      RESULT_VARIABLE _nanobind_rc)
    if(NOT _nanobind_rc EQUAL 0)
      message(FATAL_ERROR "nanobind not found for ${Python_EXECUTABLE}; "
                          "pip install nanobind (it is a build requirement in pyproject.toml)")
    endif()
    list(APPEND CMAKE_PREFIX_PATH "${_nanobind_cmake_dir}")
  endif()
  find_package(nanobind CONFIG REQUIRED)
  message(STATUS "blcore: Python             = ${Python_EXECUTABLE} (${Python_VERSION})")
  message(STATUS "blcore: nanobind           = ${nanobind_DIR} (${nanobind_VERSION})")

  file(GLOB BLCORE_PY_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/python/*.cpp")
  nanobind_add_module(_core NB_STATIC NOMINSIZE ${BLCORE_PY_SOURCES})
  target_link_libraries(_core PRIVATE blcore)
  target_compile_options(_core PRIVATE ${BLCORE_WARNING_FLAGS})
  install(TARGETS _core LIBRARY DESTINATION breakline)

  # The type stub, generated from the built module by nanobind's stubgen and
  # installed beside it as breakline/_core.pyi (in the wheel it takes the
  # place of service/breakline/_core.pyi, the checked-in copy that type
  # checkers read in the source tree; tests/test_core_stub.py fails when the
  # two differ). The pattern file states what a binding signature cannot:
  # the return type that depends on with_stats.
  nanobind_add_stub(_core_stub
    MODULE _core
    OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/_core.pyi"
    PYTHON_PATH $<TARGET_FILE_DIR:_core>
    PATTERN_FILE "${CMAKE_CURRENT_SOURCE_DIR}/python/_core.stubpatterns"
    DEPENDS _core)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/_core.pyi" DESTINATION breakline)
endif()

# ---------------------------------------------------------------------------
# C++ tests
# ---------------------------------------------------------------------------
if(BLCORE_BUILD_TESTS)
  enable_testing()
  # test_*.cpp: the tests; fuzz_*.cpp: libFuzzer targets that build as tests too (a main replaying a corpus)
  file(GLOB BLCORE_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp"
       "${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz_*.cpp")
  # Any other .cpp in core/tests is shared test support code (no main()).
  file(GLOB BLCORE_TEST_ALL_CPP CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cpp")
  set(BLCORE_TEST_SUPPORT_SOURCES ${BLCORE_TEST_ALL_CPP})
  if(BLCORE_TEST_SOURCES)
    list(REMOVE_ITEM BLCORE_TEST_SUPPORT_SOURCES ${BLCORE_TEST_SOURCES})
  endif()

  if(BLCORE_TEST_SUPPORT_SOURCES)
    add_library(blcore_test_support STATIC ${BLCORE_TEST_SUPPORT_SOURCES})
    target_link_libraries(blcore_test_support PUBLIC blcore)
    target_include_directories(blcore_test_support PUBLIC
      "${CMAKE_CURRENT_SOURCE_DIR}/tests" "${CMAKE_CURRENT_SOURCE_DIR}/src")
    target_compile_options(blcore_test_support PRIVATE ${BLCORE_WARNING_FLAGS})
  endif()

  set(_san_env
      "ASAN_OPTIONS=halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
      "UBSAN_OPTIONS=halt_on_error=1:abort_on_error=1:print_stacktrace=1")

  list(LENGTH BLCORE_TEST_SOURCES _n_tests)
  message(STATUS "blcore: ${_n_tests} C++ test file(s) in core/tests")
  foreach(_src IN LISTS BLCORE_TEST_SOURCES)
    get_filename_component(_name "${_src}" NAME_WE)
    add_executable(${_name} "${_src}")
    # Tests may use internal headers from core/src as well as core/include.
    target_include_directories(${_name} PRIVATE
      "${CMAKE_CURRENT_SOURCE_DIR}/tests" "${CMAKE_CURRENT_SOURCE_DIR}/src")
    target_compile_options(${_name} PRIVATE ${BLCORE_WARNING_FLAGS})
    if(TARGET blcore_test_support)
      target_link_libraries(${_name} PRIVATE blcore_test_support)
    else()
      target_link_libraries(${_name} PRIVATE blcore)
    endif()
    add_test(NAME ${_name} COMMAND ${_name} WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/tests")
    set_tests_properties(${_name} PROPERTIES TIMEOUT 600)
    if(BLCORE_SANITIZE)
      set_tests_properties(${_name} PROPERTIES ENVIRONMENT "${_san_env}")
    endif()
  endforeach()
endif()
