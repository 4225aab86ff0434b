/*
{%- for line in banner %}
 *{{ line }}
{%- endfor %}
 */
#include <avr/interrupt.h>
#include <avr/io.h>

#include "{{ name }}.h"

/* Timer2 compare matches per control step (a software postscaler). */
#define RIP_TIMER2_MATCHES {{ t2_matches }}u

/* The controller and its last inputs and outputs (watch them in a debugger). */
static {{ name }}_state controller;
static {{ name }}_in    inputs;
static {{ name }}_out   outputs;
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
    {{ name }}_step(&controller, &inputs, &outputs);
{%- for line in writes %}
    {{ line }}
{%- endfor %}
}

int main(void)
{
{%- for line in setup %}
    {{ line }}
{%- endfor %}
    {{ name }}_init(&controller);
    sei();
    for (;;) {
    }
}
