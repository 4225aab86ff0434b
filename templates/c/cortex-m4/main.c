/*
{%- for line in banner %}
 *{{ line }}
{%- endfor %}
 */
#include "{{ name }}.h"
#include "board.h"

#define RIP_SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define RIP_SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define RIP_SYST_CVR (*(volatile uint32_t *)0xE000E018u)

/* SysTick reload: {{ systick_doc }} */
#define RIP_SYSTICK_LOAD {{ systick_load }}u

/* The controller and its last inputs and outputs (watch them in a debugger). */
static {{ name }}_state controller;
static {{ name }}_in    inputs;
static {{ name }}_out   outputs;

void SysTick_Handler(void);

/* One control step per SysTick interrupt: read, step, write. */
void SysTick_Handler(void)
{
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
    rip_board_init({{ pwm_period }});
    {{ name }}_init(&controller);
    RIP_SYST_RVR = RIP_SYSTICK_LOAD;
    RIP_SYST_CVR = 0u;
    RIP_SYST_CSR = 7u; /* enabled, interrupt, processor clock */
    for (;;) {
        __asm volatile("wfi");
    }
}
