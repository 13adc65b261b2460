# The AVR build: Debian's Arduino core (arduino-core-avr) as a static library, and one ELF
# per board with its flash and SRAM use printed (avr-size) and an Intel HEX for avrdude.
enable_language(ASM)
set(ARDUINO_AVR /usr/share/arduino/hardware/arduino/avr)
set(ARDUINO_CORE ${ARDUINO_AVR}/cores/arduino)
set(MCU_FLAGS -mmcu=${AVR_MCU} -DF_CPU=${AVR_F_CPU} -DARDUINO=10819 -DARDUINO_AVR_MEGA2560
    -DARDUINO_ARCH_AVR)
set(OPT_FLAGS -Os -ffunction-sections -fdata-sections -flto)
add_compile_options(${MCU_FLAGS} ${OPT_FLAGS}
  "$<$<COMPILE_LANGUAGE:CXX>:-Wall;-Wextra>"
  "$<$<COMPILE_LANGUAGE:CXX>:-std=gnu++11;-fno-exceptions;-fno-rtti;-fno-threadsafe-statics;-DDECIMAL_DIG=__DECIMAL_DIG__>")
add_link_options(-mmcu=${AVR_MCU} -Os -flto -Wl,--gc-sections)

file(GLOB CORE_C ${ARDUINO_CORE}/*.c)
file(GLOB CORE_CXX ${ARDUINO_CORE}/*.cpp)
add_library(arduino_core STATIC ${CORE_C} ${CORE_CXX} ${ARDUINO_CORE}/wiring_pulse.S
  ${ARDUINO_AVR}/libraries/SPI/src/SPI.cpp ${ARDUINO_AVR}/libraries/Wire/src/Wire.cpp
  ${ARDUINO_AVR}/libraries/Wire/src/utility/twi.c)
target_include_directories(arduino_core PUBLIC ${ARDUINO_CORE} ${ARDUINO_AVR}/variants/mega
  ${ARDUINO_AVR}/libraries/SPI/src ${ARDUINO_AVR}/libraries/Wire/src)
# Debian's core is not ours to fix (new.cpp's unused parameters, twi.c's empty declarations):
# its warnings are off; our sources keep -Wall -Wextra.
target_compile_options(arduino_core PRIVATE -w)

foreach(board rescuerunner egoboat)
  add_executable(${board} ${board}/${board}.cpp avr/arduino_hardware.cpp avr/transport.cpp
    ${CORE_SOURCES})
  set_target_properties(${board} PROPERTIES SUFFIX ".elf")
  target_include_directories(${board} PRIVATE core avr)
  target_link_libraries(${board} arduino_core)
  add_custom_command(TARGET ${board} POST_BUILD
    COMMAND avr-objcopy -O ihex -R .eeprom $<TARGET_FILE:${board}> ${board}.hex
    COMMAND avr-size -C --mcu=${AVR_MCU} $<TARGET_FILE:${board}>
    VERBATIM)
endforeach()
