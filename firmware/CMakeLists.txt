# quadsim firmware: the portable C99 core, built for the host (tests, shared library for Python) here;
# the Cortex-M4F cross build is in arm/Makefile, the libFuzzer build in fuzz/Makefile.
cmake_minimum_required(VERSION 3.16)
project(quadsim_firmware C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# float32 everywhere: any silent promotion to double is an error.
set(QUADSIM_WARNINGS -Wall -Wextra -Werror -Wdouble-promotion -Wfloat-conversion -Wshadow -Wvla)

set(CORE_SOURCES
  src/fmath.c
  src/kinematics.c
  src/servo.c
  src/robot.c
  src/walkscript.c
  src/sag.c
  src/fw_state.c
  src/protocol.c
)

# The core as position-independent objects, shared by the static library, the shared library and the tests.
add_library(quadsim_core_obj OBJECT ${CORE_SOURCES})
target_include_directories(quadsim_core_obj PUBLIC include)
target_compile_options(quadsim_core_obj PRIVATE ${QUADSIM_WARNINGS})
set_target_properties(quadsim_core_obj PROPERTIES POSITION_INDEPENDENT_CODE ON)

find_library(MATH_LIBRARY m)

add_library(quadsim_core STATIC $<TARGET_OBJECTS:quadsim_core_obj>)
target_include_directories(quadsim_core PUBLIC include)
if(MATH_LIBRARY)
  target_link_libraries(quadsim_core PUBLIC ${MATH_LIBRARY})
endif()

# Shared library for the Python binding (quadsim/firmware/binding.py, loaded with cffi).
add_library(quadsim_fw SHARED $<TARGET_OBJECTS:quadsim_core_obj> src/fw_api.c)
target_include_directories(quadsim_fw PRIVATE include)
target_compile_options(quadsim_fw PRIVATE ${QUADSIM_WARNINGS})
if(MATH_LIBRARY)
  target_link_libraries(quadsim_fw PRIVATE ${MATH_LIBRARY})
endif()

# The main-loop body and the host HAL (records pulses, in-memory UART).
add_library(quadsim_app_host STATIC src/app.c hal/host/hal_host.c)
target_include_directories(quadsim_app_host PUBLIC include hal hal/host)
target_compile_options(quadsim_app_host PRIVATE ${QUADSIM_WARNINGS})
target_link_libraries(quadsim_app_host PUBLIC quadsim_core)

enable_testing()
find_path(CMOCKA_INCLUDE_DIR cmocka.h REQUIRED)
find_library(CMOCKA_LIBRARY cmocka REQUIRED)

foreach(name fmath kinematics servo walkscript sag protocol app app_halves)
  add_executable(test_${name} tests/test_${name}.c)
  target_include_directories(test_${name} PRIVATE tests tests/vectors ${CMOCKA_INCLUDE_DIR})
  target_compile_options(test_${name} PRIVATE ${QUADSIM_WARNINGS})
  target_compile_definitions(test_${name} PRIVATE
    PROTOCOL_VECTORS_FILE="${CMAKE_CURRENT_SOURCE_DIR}/tests/vectors/protocol_vectors.txt")
  target_link_libraries(test_${name} PRIVATE quadsim_app_host ${CMOCKA_LIBRARY})
  add_test(NAME ${name} COMMAND test_${name})
endforeach()
