/*
{%- for line in banner %}
 *{{ line }}
{%- endfor %}
 */
#include <avr/interrupt.h>
#include <avr/io.h>

#include "{{ name }}.h"
{%- if link %}
#include "rip_link.h"
{%- endif %}

/* Timer2 compare matches per control step (a software postscaler). */
#define RIP_TIMER2_MATCHES {{ t2_matches }}u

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
static volatile uint16_t rip_matches;
{%- if has_adc %}

/* One conversion of ADC input `mux` against AVcc, right-adjusted: 0..1023. */
static uint16_t rip_adc_read(uint8_t mux)
{
    ADMUX = (uint8_t)((1u << REFS0) | mux);
    ADCSRA |= (uint8_t)(1u << ADSC);
    while ((ADCSRA & (1u << ADSC)) != 0u) {
    }
    return ADC;
}
{%- endif %}

/* Timer2 CTC: every RIP_TIMER2_MATCHES matches, one control step. */
ISR(TIMER2_COMPA_vect)
{
    rip_matches++;
    if (rip_matches < RIP_TIMER2_MATCHES) {
        return;
    }
    rip_matches = 0u;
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
    sei();
    for (;;) {
{%- if link %}
        /* The rip link, between control interrupts: bytes in, telemetry framed, bytes out. */
        uint8_t byte = 0u;
        if ((UCSR0A & (1u << RXC0)) != 0u) {
            rip_link_receive(UDR0);
        }
        rip_link_poll();
        if ((UCSR0A & (1u << UDRE0)) != 0u && rip_link_transmit(&byte)) {
            UDR0 = byte;
        }
{%- endif %}
    }
}
