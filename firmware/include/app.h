/* The firmware's main loop body: UART bytes -> protocol, and the 50 Hz control tick -> servo pulses.
 * The only core module that calls the HAL. */
#ifndef QUADSIM_APP_H
#define QUADSIM_APP_H

#include <stdint.h>

#include "fw_state.h"
#include "protocol.h"

/* Control period (ms) at the servo update rate of 50 Hz. */
#define APP_CONTROL_PERIOD_MS 20u

typedef struct {
    fw_state_t fw;
    proto_parser_t parser;
    uint32_t last_tick_ms;
    uint16_t battery_adc_raw; /* last battery sample, raw 12 bit */
    uint8_t ik_errors;        /* control ticks with an unreachable foot target (saturating) */
} app_t;

void app_init(app_t *app, const ws_params_t *params);
/* Handle every waiting UART byte, then run the control tick if a period has elapsed. */
void app_poll(app_t *app);

#endif /* QUADSIM_APP_H */
