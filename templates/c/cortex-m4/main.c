/*
{%- for line in banner %}
 *{{ line }}
{%- endfor %}
 */
#include "{{ name }}.h"
#include "board.h"
{%- if link %}
#include "rip_link.h"
{%- endif %}

#define RIP_SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define RIP_SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define RIP_SYST_CVR (*(volatile uint32_t *)0xE000E018u)

/* SysTick reload: {{ systick_doc }} */
#define RIP_SYSTICK_LOAD {{ systick_load }}u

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

void SysTick_Handler(void);

/* One control step per SysTick interrupt: read, step, write. */
void SysTick_Handler(void)
{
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
    rip_board_init({{ pwm_period }});
    {{ name }}_init(&controller);
{%- if has_params %}
    {{ name }}_params_init(&{{ name }}_params);
{%- endif %}
    RIP_SYST_RVR = RIP_SYSTICK_LOAD;
    RIP_SYST_CVR = 0u;
{%- if link %}
    rip_board_serial_open({{ serial_divider }}u); /* {{ serial_doc }} */
    rip_link_init();
{%- endif %}
    RIP_SYST_CSR = 7u; /* enabled, interrupt, processor clock */
    for (;;) {
{%- if link %}
        /* The rip link, between control interrupts: bytes in, telemetry framed, bytes out. */
        uint8_t byte = 0u;
        if (rip_board_serial_read(&byte)) {
            rip_link_receive(byte);
        }
        rip_link_poll();
        if (rip_board_serial_ready() && rip_link_transmit(&byte)) {
            rip_board_serial_write(byte);
        }
{%- else %}
        __asm volatile("wfi");
{%- endif %}
    }
}
