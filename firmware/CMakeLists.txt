# One tree, three builds (docs/firmware.md; `make firmware` runs all three):
#   host  (g++):     the core as a library, GoogleTest suite, the SITL process, the simavr harness
#   avr   (avr-gcc, -DCMAKE_TOOLCHAIN_FILE=cmake/avr-gcc.cmake): rescuerunner.elf, egoboat.elf
#   fuzz  (clang++, -DFLEET_FUZZ=ON): libFuzzer targets on the protocol parser, the NMEA reader
#                                     and the IMU's calibration and fusion
cmake_minimum_required(VERSION 3.16)
project(fleet_firmware CXX C)

set(CORE_SOURCES core/protocol.cpp core/nmea.cpp core/compass.cpp core/boards.cpp)
option(FLEET_FUZZ "build the libFuzzer targets (clang)" OFF)

if(CMAKE_SYSTEM_NAME STREQUAL "Generic")  # AVR
  include(cmake/avr.cmake)
elseif(FLEET_FUZZ)
  set(CMAKE_CXX_STANDARD 11)
  set(SAN -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  foreach(target fuzz_protocol fuzz_nmea fuzz_compass)
    add_executable(${target} fuzz/${target}.cpp ${CORE_SOURCES})
    target_include_directories(${target} PRIVATE core)
    target_compile_options(${target} PRIVATE -g -O1 ${SAN})
    target_link_options(${target} PRIVATE ${SAN})
  endforeach()
else()  # host
  set(CMAKE_CXX_STANDARD 14)  # GoogleTest 1.12 wants C++14; the core itself is C++11
  set(WARNINGS -Wall -Wextra -Werror)
  add_library(fleet_core STATIC ${CORE_SOURCES})
  target_include_directories(fleet_core PUBLIC core)
  target_compile_options(fleet_core PRIVATE ${WARNINGS} -std=c++11)

  add_executable(sitl host/sitl.cpp)
  target_include_directories(sitl PRIVATE host)
  target_link_libraries(sitl fleet_core)
  target_compile_options(sitl PRIVATE ${WARNINGS})

  add_executable(simavr_bridge avr/simavr_bridge.c)
  target_include_directories(simavr_bridge PRIVATE /usr/include/simavr host)
  target_link_libraries(simavr_bridge simavr simavrparts pthread)

  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  add_executable(firmware_tests tests/test_protocol.cpp tests/test_nmea.cpp tests/test_boards.cpp
    tests/test_compass.cpp)
  target_link_libraries(firmware_tests fleet_core GTest::gtest_main)
  target_compile_options(firmware_tests PRIVATE ${WARNINGS})
  include(GoogleTest)
  gtest_discover_tests(firmware_tests)
endif()
