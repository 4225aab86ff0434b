/*
{%- for line in banner %}
 *{{ line }}
{%- endfor %}
 *
 * Datasheet: Microchip ATmega48A/PA/88A/PA/168A/PA/328/P, DS40002061A ("DS" below; the same
 * chapter numbers as Atmel's 8271).
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>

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

/* MCUSR as the last reset left it (DS 11.9, MCUSR: bit 3 WDRF watchdog, 2 BORF brown-out,
 * 1 EXTRF external, 0 PORF power-on), for the debugger; in .noinit, which the C run-time does
 * not clear. */
uint8_t rip_reset_flags __attribute__((section(".noinit")));

/* Before the C run-time (avr-libc's .init3): after a watchdog reset the watchdog is still on
 * with its shortest time-out, about 16 ms (DS 11.8), and WDRF forces WDE on until it is
 * cleared (DS 11.9, WDTCSR, WDE): clear MCUSR, then turn the watchdog off with the timed
 * sequence (wdt_disable: WDCE and WDE, then 0 within four cycles), or the start-up could be
 * reset again and again. */
void rip_early_init(void) __attribute__((naked, used, section(".init3")));
void rip_early_init(void)
{
    rip_reset_flags = MCUSR;
    MCUSR = 0u;
    wdt_disable();
}

/* The safe state: every bridge input off. Timer1's compare outputs disconnected (COM1x1:0 = 0,
 * DS 16.11, TCCR1A) hand OC1A/OC1B back to PORTB, whose bits are 0, so the duty pins drive
 * low; the direction pins are cleared. */
static inline void rip_bridge_off(void)
{
{%- for line in off %}
    {{ line }}
{%- endfor %}
}
{%- if let Some(t) = trip %}

/* The driver's fault output on {{ t.pin_doc }}: INT{{ t.int }} ({{ t.edge_doc }}) forces the
 * bridge off and latches here until reset. */
volatile uint8_t rip_tripped;

/* INT{{ t.int }}: the driver reports a fault. The bridge off at once, latched until reset (the step
 * writes no output while it is set), and no further INT{{ t.int }} interrupts. */
ISR(INT{{ t.int }}_vect)
{
    rip_bridge_off();
    rip_tripped = 1u;
    EIMSK &= (uint8_t)~(1u << INT{{ t.int }}); /* DS 13.2, EIMSK */
}
{%- endif %}

/* Every interrupt vector this firmware does not use jumps here (avr-libc's BADISR_vect; the
 * vectors are DS 12, Interrupts): the bridge off, then a watchdog reset in about 16 ms
 * (WDTO_15MS, DS 11.8, Table 11-2), which leaves every pin an input (DS 11.1). */
ISR(BADISR_vect)
{
    rip_bridge_off();
    wdt_enable(WDTO_15MS);
    for (;;) {
    }
}
{%- if link %}

/* USART0's receiver, interrupt-driven: each byte goes into a ring the main loop empties. The
 * control step runs with interrupts enabled, so this runs within a few cycles of a byte's
 * arrival and the USART's two-byte buffer (DS 20.7) never overruns; the ring holds what
 * arrives while the step keeps the main loop from reading:
 * {{ rx_doc }}. */
/* A power of two, at most 128: byte counters tell full from empty. */
#define RIP_RX_SIZE {{ rx_size }}u
static volatile uint8_t rip_rx[RIP_RX_SIZE];
static volatile uint8_t rip_rx_head;
static volatile uint8_t rip_rx_tail;
/* Bytes lost, for the debugger: the USART's data overrun (DOR0, DS 20.11, UCSR0A) or a full
 * ring. */
volatile uint8_t rip_rx_overruns;

ISR(USART_RX_vect)
{
    /* DOR0 is valid until UDR0 is read (DS 20.11, UCSR0A). */
    if ((UCSR0A & (1u << DOR0)) != 0u) {
        rip_rx_overruns++;
    }
    const uint8_t byte = UDR0;
    if ((uint8_t)(rip_rx_head - rip_rx_tail) >= RIP_RX_SIZE) {
        rip_rx_overruns++;
        return;
    }
    rip_rx[rip_rx_head & (RIP_RX_SIZE - 1u)] = byte;
    rip_rx_head++;
}
{%- endif %}
{%- if has_adc %}

/* One conversion of ADC input `mux` against AVcc, right-adjusted: 0..1023 (DS 24.9, ADMUX). */
static uint16_t rip_adc_read(uint8_t mux)
{
    ADMUX = (uint8_t)((1u << REFS0) | mux);
    ADCSRA |= (uint8_t)(1u << ADSC);
    while ((ADCSRA & (1u << ADSC)) != 0u) {
    }
    return ADC;
}
{%- endif %}

/* Timer2 CTC: every RIP_TIMER2_MATCHES matches, one control step.
{%- if nested %}
 * The step runs with interrupts enabled: {{ nested_doc }}.
 * Timer2's own interrupt is masked, so no step starts inside another; a match during the step
 * sets OCF2A and is counted when the step ends. The outputs are written with interrupts off.
{%- endif %} */
ISR(TIMER2_COMPA_vect)
{
    rip_matches++;
    if (rip_matches < RIP_TIMER2_MATCHES) {
        return;
    }
    rip_matches = 0u;
{%- if nested %}
    TIMSK2 = 0u;
    sei();
{%- endif %}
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
{%- if nested %}
    cli();
{%- endif %}
{%- if trip.is_some() %}
    if (rip_tripped == 0u) {
{%- for line in writes %}
        {{ line }}
{%- endfor %}
    }
{%- else %}
{%- for line in writes %}
    {{ line }}
{%- endfor %}
{%- endif %}
{%- if let Some(failed) = status %}
    if ({{ failed }}) {
        PORTB |= (uint8_t)(1u << 5); /* PB5 (D13, LED): a calibration failed, the bridge is off */
    }
{%- endif %}
{%- if link %}
    rip_link_sample(&controller, &inputs, &outputs);
{%- endif %}
{%- if nested %}
    TIMSK2 = (uint8_t)(1u << OCIE2A);
{%- endif %}
{%- if watchdog.is_some() %}
    wdt_reset(); /* the step completed: the watchdog serviced (WDR) */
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
{%- if let Some(w) = watchdog %}
    /* The watchdog in system reset mode, serviced at the end of every step that completed:
     * {{ w.doc }}.
     * A step that stops running resets the chip, and the reset leaves the bridge pins inputs
     * (DS 11.1). */
    wdt_enable({{ w.wdto }});
{%- endif %}
    sei();
    for (;;) {
{%- if link %}
        /* The rip link, between control steps: bytes in, telemetry framed, bytes out. */
        while (rip_rx_tail != rip_rx_head) {
            const uint8_t in = rip_rx[rip_rx_tail & (RIP_RX_SIZE - 1u)];
            rip_rx_tail++;
            rip_link_receive(in);
        }
        rip_link_poll();
        uint8_t byte = 0u;
        if ((UCSR0A & (1u << UDRE0)) != 0u && rip_link_transmit(&byte)) {
            UDR0 = byte;
        }
{%- endif %}
    }
}
