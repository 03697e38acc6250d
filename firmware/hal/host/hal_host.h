/* Host HAL test hooks: feed UART bytes, collect replies, set the clock and the ADC, read pulses. */
#ifndef QUADSIM_HAL_HOST_H
#define QUADSIM_HAL_HOST_H

#include <stddef.h>
#include <stdint.h>

#include "hal.h"

#define HAL_HOST_UART_BYTES 1024u

void hal_host_reset(void);
/* Bytes for the firmware to read; returns how many fitted. */
size_t hal_host_uart_push_rx(const uint8_t *data, size_t len);
/* Bytes the firmware wrote since the last call; returns how many were copied. */
size_t hal_host_uart_take_tx(uint8_t *out, size_t cap);
void hal_host_set_millis(uint32_t now_ms);
void hal_host_set_battery_adc(uint16_t raw);
/* Last compare value written to a channel, and how many writes it has seen. */
uint32_t hal_host_servo_ticks(uint8_t channel);
uint32_t hal_host_servo_writes(uint8_t channel);

#endif /* QUADSIM_HAL_HOST_H */
