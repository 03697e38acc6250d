/* Host HAL: static in-memory buffers, so tests see exactly what the firmware did. */
#include "hal_host.h"

#include <string.h>

static struct {
    uint8_t rx[HAL_HOST_UART_BYTES];
    size_t rx_head, rx_len;
    uint8_t tx[HAL_HOST_UART_BYTES];
    size_t tx_len;
    uint32_t now_ms;
    uint16_t adc_raw;
    uint32_t servo_ticks[HAL_SERVO_CHANNELS];
    uint32_t servo_writes[HAL_SERVO_CHANNELS];
} host;

void hal_host_reset(void)
{
    memset(&host, 0, sizeof host);
}

size_t hal_host_uart_push_rx(const uint8_t *data, size_t len)
{
    size_t n = 0;
    while (n < len && host.rx_len < HAL_HOST_UART_BYTES) {
        host.rx[(host.rx_head + host.rx_len) % HAL_HOST_UART_BYTES] = data[n++];
        host.rx_len++;
    }
    return n;
}

size_t hal_host_uart_take_tx(uint8_t *out, size_t cap)
{
    const size_t n = host.tx_len < cap ? host.tx_len : cap;
    memcpy(out, host.tx, n);
    memmove(host.tx, host.tx + n, host.tx_len - n);
    host.tx_len -= n;
    return n;
}

void hal_host_set_millis(uint32_t now_ms)
{
    host.now_ms = now_ms;
}

void hal_host_set_battery_adc(uint16_t raw)
{
    host.adc_raw = raw;
}

uint32_t hal_host_servo_ticks(uint8_t channel)
{
    return channel < HAL_SERVO_CHANNELS ? host.servo_ticks[channel] : 0u;
}

uint32_t hal_host_servo_writes(uint8_t channel)
{
    return channel < HAL_SERVO_CHANNELS ? host.servo_writes[channel] : 0u;
}

void hal_servo_set_ticks(uint8_t channel, uint32_t compare_ticks)
{
    if (channel < HAL_SERVO_CHANNELS) {
        host.servo_ticks[channel] = compare_ticks;
        host.servo_writes[channel]++;
    }
}

int hal_uart_read_byte(uint8_t *byte)
{
    if (host.rx_len == 0) {
        return 0;
    }
    *byte = host.rx[host.rx_head];
    host.rx_head = (host.rx_head + 1) % HAL_HOST_UART_BYTES;
    host.rx_len--;
    return 1;
}

size_t hal_uart_write(const uint8_t *data, size_t len)
{
    size_t n = 0;
    while (n < len && host.tx_len < HAL_HOST_UART_BYTES) {
        host.tx[host.tx_len++] = data[n++];
    }
    return n;
}

uint16_t hal_battery_adc_read(void)
{
    return host.adc_raw;
}

uint32_t hal_millis(void)
{
    return host.now_ms;
}
