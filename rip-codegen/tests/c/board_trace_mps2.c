/*
 * board_trace_mps2.c - a board layer for the generated Cortex-M4 firmware on QEMU's mps2-an386
 * that records every direction-pin write, for rip-codegen/tests/pin_trace.rs. It replaces
 * board_mps2.c and is linked with the generated main.c, startup.c and core.
 *
 * Each ADC read (one per step) returns the next reading of rip_trace_adc[] and prints
 * "S step reading"; each rip_board_pin_write prints "W channel level", in the order main.c calls
 * it; both go to UART0 (QEMU's -serial). After RIP_TRACE_STEPS steps it prints "E" and stops.
 */
#include "board.h"

#define RIP_TRACE_STEPS 140u

#define UART0_DATA    (*(volatile uint32_t *)0x40004000u)
#define UART0_STATE   (*(volatile uint32_t *)0x40004004u)
#define UART0_CTRL    (*(volatile uint32_t *)0x40004008u)
#define UART0_BAUDDIV (*(volatile uint32_t *)0x40004010u)

/* ADC0 readings, counts: the example's setpoint is 2048 and its gate +-114 counts; below it
 * drives forward, above it reverse, 2600 is outside the gate (off). Runs of different lengths. */
static const uint16_t rip_trace_adc[] = {2000u, 2100u, 2000u, 2100u, 2100u, 2000u, 2000u,
                                         2000u, 2100u, 2600u, 2000u, 2600u, 2100u, 2000u};

volatile uint16_t rip_board_adc[RIP_BOARD_ADC_CHANNELS];
volatile int32_t rip_board_encoder[2];
volatile rip_board_outputs rip_board_pwm;
static uint32_t rip_trace_step;

static void put(char c)
{
    while ((UART0_STATE & 1u) != 0u) {
    }
    UART0_DATA = (uint32_t)(unsigned char)c;
}

static void put_u32(uint32_t v)
{
    char digits[10];
    uint32_t n = 0u;
    do {
        digits[n] = (char)('0' + (char)(v % 10u));
        n++;
        v /= 10u;
    } while (v != 0u);
    put(' ');
    while (n > 0u) {
        n--;
        put(digits[n]);
    }
}

void rip_board_init(uint16_t pwm_period)
{
    (void)pwm_period;
    UART0_BAUDDIV = 16u;
    UART0_CTRL = 1u; /* TX enabled */
}

uint16_t rip_board_adc_read(uint32_t channel)
{
    (void)channel;
    if (rip_trace_step == RIP_TRACE_STEPS) {
        put('E');
        put('\n');
        for (;;) {
        }
    }
    const uint16_t reading = rip_trace_adc[rip_trace_step % (sizeof rip_trace_adc / sizeof rip_trace_adc[0])];
    put('S');
    put_u32(rip_trace_step);
    put_u32(reading);
    put('\n');
    rip_trace_step++;
    return reading;
}

int32_t rip_board_encoder_read(uint32_t channel)
{
    return channel < 2u ? rip_board_encoder[channel] : 0;
}

void rip_board_pwm_write(uint32_t channel, uint16_t counts)
{
    if (channel >= 1u && channel <= RIP_BOARD_PWM_CHANNELS) {
        rip_board_pwm.duty[channel - 1u] = counts;
    }
}

void rip_board_pin_write(uint32_t channel, bool level)
{
    put('W');
    put_u32(channel);
    put_u32(level ? 1u : 0u);
    put('\n');
    if (channel >= 1u && channel <= RIP_BOARD_PWM_CHANNELS) {
        rip_board_pwm.level[channel - 1u] = level;
    }
}
