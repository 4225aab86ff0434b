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
{%- if has_adc %}

/* One regular conversion of ADC1 channel `channel`: 12 bits, right-aligned, 0..4095. */
static uint16_t rip_adc_read(uint32_t channel)
{
    ADC1->SQR3 = channel;
    ADC1->CR2 |= ADC_CR2_SWSTART;
    while ((ADC1->SR & ADC_SR_EOC) == 0u) {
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
{%- for line in writes %}
    {{ line }}
{%- endfor %}
{%- if link %}
    rip_link_sample(&controller, &inputs, &outputs);
{%- endif %}
}

int main(void)
{
    rip_clock_init();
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
{%- for line in start %}
    {{ line }}
{%- endfor %}
    for (;;) {
{%- if link %}
        /* The rip link, between control interrupts: bytes in, telemetry framed, bytes out. */
        uint8_t byte = 0u;
        if ((USART2->SR & USART_SR_RXNE) != 0u) {
            rip_link_receive((uint8_t)USART2->DR);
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
