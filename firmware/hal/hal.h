/* The hardware the firmware needs, and nothing more. One implementation per platform: hal/host/ for
 * tests (records pulses, in-memory UART), hal/stm32l476/ for the robot. */
#ifndef QUADSIM_HAL_H
#define QUADSIM_HAL_H

#include <stddef.h>
#include <stdint.h>

#define HAL_SERVO_CHANNELS 12u

/* Set servo `channel` (leg * 3 + joint) to a PWM timer compare value (ticks). */
void hal_servo_set_ticks(uint8_t channel, uint32_t compare_ticks);
/* Read one received UART byte; returns 1 if there was one, 0 if none is waiting. */
int hal_uart_read_byte(uint8_t *byte);
/* Queue bytes for UART transmission; returns how many were accepted. */
size_t hal_uart_write(const uint8_t *data, size_t len);
/* Raw battery voltage ADC sample (12 bit). */
uint16_t hal_battery_adc_read(void);
/* Milliseconds since start; wraps at 2^32. */
uint32_t hal_millis(void);

#endif /* QUADSIM_HAL_H */
