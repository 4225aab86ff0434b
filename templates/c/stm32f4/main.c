/*
{%- for line in banner %}
 *{{ line }}
{%- endfor %}
 */
#include "{{ name }}.h"
#include "rip_clock.h"
#include "rip_stm32f4.h"
{%- if link %}
#include "rip_link.h"
{%- endif %}

void TIM6_DAC_IRQHandler(void);
{%- if trip.is_some() %}
void TIM1_BRK_TIM9_IRQHandler(void);
{%- endif %}
{%- if link %}
void USART2_IRQHandler(void);
{%- endif %}
void rip_fault(void);
void rip_safe_state(void);

/* The controller and its last inputs and outputs (watch them in a debugger). */
static {{ name }}_state controller;
static {{ name }}_in    inputs;
static {{ name }}_out   outputs;
{%- if has_params %}

/* The live parameters, in RAM for the debugger's watch window: set to their defaults at
 * start-up, handed to the controller every period through the bounds-checked setter (a value
 * outside its bounds is not used), and read back after the step. */
volatile {{ name }}_parameters {{ name }}_params;
{%- endif %}
{%- if trip.is_some() %}

/* Set by the trip (TIM1 break) and never cleared: the bridge stays off until the next reset.
{%- if link %}
 * The link's telemetry reads it for its tripped flag (rip_link.c).
{%- endif %} */
{% if !link %}static {% endif %}volatile uint32_t rip_tripped;
{%- endif %}
{%- if link %}

/* USART2 receive: the interrupt puts each byte in this ring, the main loop takes them out.
 * {{ rx_doc }} */
#define RIP_RX_RING {{ rx_ring }}u
static volatile uint8_t rip_rx_ring[RIP_RX_RING];
static volatile uint32_t rip_rx_head; /* written by the interrupt only */
static volatile uint32_t rip_rx_tail; /* written by the main loop only */
/* Bytes lost: the ring full (the main loop starved) or an overrun (the interrupt masked too
 * long). */
volatile uint32_t rip_rx_lost;
{%- endif %}

/* The safe state: every bridge input off. Called by every fault handler (startup.c), by the
 * trip, and when the clocks do not start.
{%- for line in safe_doc %}
 * {{ line }}
{%- endfor %}
 */
void rip_safe_state(void)
{
{%- for line in safe %}
    {{ line }}
{%- endfor %}
}
{%- if has_adc %}

/* One regular conversion of ADC1 channel `channel`: 12 bits, right-aligned, 0..4095. A
 * conversion takes 96 ADC clocks, 768 CPU cycles; one that has not ended after 100000 reads of SR
 * (at least 0.6 ms) never will: the safe state, and the watchdog resets the chip. */
static uint16_t rip_adc_read(uint32_t channel)
{
    ADC1->SQR3 = channel;
    ADC1->CR2 |= ADC_CR2_SWSTART;
    for (uint32_t n = 0u; (ADC1->SR & ADC_SR_EOC) == 0u; n++) {
        if (n == 100000u) {
            rip_fault();
        }
    }
    return (uint16_t)ADC1->DR; /* reading DR clears EOC */
}
{%- endif %}

/* TIM6 update: one control step per period. */
void TIM6_DAC_IRQHandler(void)
{
    TIM6->SR = ~TIM_SR_UIF; /* rc_w0: clear the update flag only */
{%- for line in reads %}
    {{ line }}
{%- endfor %}
{%- if has_params %}
    (void){{ name }}_set_params(&controller, &{{ name }}_params);
{%- endif %}
    {{ name }}_step(&controller, &inputs, &outputs);
{%- if has_params %}
    {{ name }}_get_params(&controller, &{{ name }}_params);
{%- endif %}
{%- if trip.is_some() %}
    /* With PRIMASK set the trip handler runs before these writes or after them, not among them. */
    __asm volatile("cpsid i" ::: "memory");
    if (rip_tripped == 0u) {
{%- for line in writes %}
        {{ line }}
{%- endfor %}
    }
    __asm volatile("cpsie i" ::: "memory");
{%- else %}
{%- for line in writes %}
    {{ line }}
{%- endfor %}
{%- endif %}
{%- if let Some(failed) = status %}
    if ({{ failed }}) {
        GPIOD->BSRR = 1u << 14u; /* PD14 (red LED) high: a calibration failed, the bridge is off */
    }
{%- endif %}
{%- if link %}
    rip_link_sample(&controller, &inputs, &outputs);
{%- endif %}
{%- if watchdog.is_some() %}
    IWDG->KR = 0xAAAAu; /* the step completed: reload the watchdog (RM0090 section 21.4.1) */
{%- endif %}
}
{%- if let Some(t) = trip %}

/* TIM1 break: {{ t }} The hardware has cleared MOE already (RM0090 section 17.3.12), and keeps it
 * cleared as AOE = 0; this drives the direction pins low too and latches the trip. */
void TIM1_BRK_TIM9_IRQHandler(void)
{
    TIM1->DIER &= ~TIM_DIER_BIE; /* once: BIF cannot be cleared while the input stays active */
    TIM1->SR = ~TIM_SR_BIF; /* rc_w0 */
    rip_tripped = 1u;
    rip_safe_state();
}
{%- endif %}
{%- if link %}

/* USART2 receive interrupt: each byte into the ring. Reading SR then DR clears RXNE and ORE
 * (RM0090 section 30.6.1). */
void USART2_IRQHandler(void)
{
    uint32_t sr = USART2->SR;
    if ((sr & (USART_SR_RXNE | USART_SR_ORE)) != 0u) {
        uint8_t byte = (uint8_t)USART2->DR;
        if ((sr & USART_SR_ORE) != 0u) {
            rip_rx_lost++;
        }
        if ((sr & USART_SR_RXNE) != 0u) {
            uint32_t head = rip_rx_head;
            if (head - rip_rx_tail < RIP_RX_RING) {
                rip_rx_ring[head % RIP_RX_RING] = byte;
                rip_rx_head = head + 1u;
            } else {
                rip_rx_lost++;
            }
        }
    }
}
{%- endif %}

int main(void)
{
    if (rip_clock_init() != RIP_CLOCK_OK) {
        /* No crystal, no PLL lock or no flash wait states: no pin has been configured yet, so the
         * bridge inputs are still the floating inputs of reset; rip_fault() keeps it so. */
        rip_fault();
    }
{%- for line in setup %}
    {{ line }}
{%- endfor %}
    {{ name }}_init(&controller);
{%- if has_params %}
    {{ name }}_params_init(&{{ name }}_params);
{%- endif %}
{%- if link %}
    rip_link_init();
{%- endif %}
{%- if let Some(w) = watchdog %}
{%- for line in w %}
    {{ line }}
{%- endfor %}
{%- endif %}
{%- for line in start %}
    {{ line }}
{%- endfor %}
    for (;;) {
{%- if link %}
        /* The rip link, between control interrupts: bytes in, telemetry framed, bytes out. */
        uint8_t byte = 0u;
        uint32_t tail = rip_rx_tail;
        if (tail != rip_rx_head) {
            rip_link_receive(rip_rx_ring[tail % RIP_RX_RING]);
            rip_rx_tail = tail + 1u;
        }
        rip_link_poll();
        if ((USART2->SR & USART_SR_TXE) != 0u && rip_link_transmit(&byte)) {
            USART2->DR = byte;
        }
{%- else %}
        /* The control step runs in TIM6's interrupt; this loop is free for the host link. */
{%- endif %}
    }
}
