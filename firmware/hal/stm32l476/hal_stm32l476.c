/* STM32L476 HAL, register level: TIM2/3/4 CCR1..4 for the 12 servos, USART2 for the link, ADC1 for the
 * battery, SysTick for the clock. Clock tree, GPIO and peripheral set-up are not done here yet: this
 * file exists so the size-measurement image links the real call paths. */
#include <stdint.h>

#include "hal.h"

#define REG(addr) (*(volatile uint32_t *)(addr))
static const uint32_t tim_base[3] = {0x40000000u, 0x40000400u, 0x40000800u}; /* TIM2, TIM3, TIM4 */
#define TIM_CCR1_OFFSET 0x34u
#define USART2_BASE 0x40004400u
#define USART_ISR (USART2_BASE + 0x1Cu)
#define USART_RDR (USART2_BASE + 0x24u)
#define USART_TDR (USART2_BASE + 0x28u)
#define USART_ISR_RXNE (1u << 5)
#define USART_ISR_TXE (1u << 7)
#define ADC1_DR 0x50040040u

static volatile uint32_t millis_count;

void SysTick_Handler(void);
void SysTick_Handler(void)
{
    millis_count++;
}

void hal_servo_set_ticks(uint8_t channel, uint32_t compare_ticks)
{
    if (channel < HAL_SERVO_CHANNELS) {
        REG(tim_base[channel / 4u] + TIM_CCR1_OFFSET + 4u * (channel % 4u)) = compare_ticks;
    }
}

int hal_uart_read_byte(uint8_t *byte)
{
    if ((REG(USART_ISR) & USART_ISR_RXNE) == 0u) {
        return 0;
    }
    *byte = (uint8_t)REG(USART_RDR);
    return 1;
}

size_t hal_uart_write(const uint8_t *data, size_t len)
{
    for (size_t i = 0; i < len; i++) {
        while ((REG(USART_ISR) & USART_ISR_TXE) == 0u) {
        }
        REG(USART_TDR) = data[i];
    }
    return len;
}

uint16_t hal_battery_adc_read(void)
{
    return (uint16_t)(REG(ADC1_DR) & 0xFFFu);
}

uint32_t hal_millis(void)
{
    return millis_count;
}
