/*
 * simavr_pin_trace.c - runs a generated ATmega328P firmware (main.c, not the PIL build) on
 * simavr and traces its two direction pins, for rip-codegen/tests/pin_trace.rs.
 *
 *   simavr_pin_trace FIRMWARE.elf PORTBIT_A PORTBIT_B ADC_CHANNEL < millivolts
 *
 * PORTBIT is a port letter and a bit, e.g. D7. Each line of stdin is the voltage (mV, AVcc =
 * 5000 mV) the ADC channel reads at one conversion: simavr raises ADC_IRQ_OUT_TRIGGER when a
 * conversion starts, and the next line is fed then. When stdin runs out the run ends.
 *
 * A run with no conversion for 1 s of emulated time fails (exit 1): the firmware hung.
 *
 * stdout, one event a line, in the order simavr reports them:
 *   "C cycle mv"         a conversion started and reads mv
 *   "P cycle pin level"  direction pin 0 (A) or 1 (B) changed to level, at that CPU cycle
 *   "E cycle"            the end
 */
#include <simavr/avr_adc.h>
#include <simavr/avr_ioport.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_irq.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static avr_t *avr;
static avr_irq_t *adc_in;
static int done;
static int level[2] = {-1, -1};
static avr_cycle_count_t last_conversion;

/* A firmware that stops converting for this long (1 s at 16 MHz) has hung. */
#define SILENCE_CYCLES 16000000ull

static void pin_changed(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    const int pin = (int)(intptr_t)param;
    const int v = value != 0u;
    if (v != level[pin]) {
        level[pin] = v;
        printf("P %llu %d %d\n", (unsigned long long)avr->cycle, pin, v);
    }
}

static void conversion_started(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    (void)param;
    char line[64];
    if (done || fgets(line, sizeof line, stdin) == NULL) {
        done = 1;
        return;
    }
    const unsigned long mv = strtoul(line, NULL, 10);
    last_conversion = avr->cycle;
    printf("C %llu %lu\n", (unsigned long long)avr->cycle, mv);
    avr_raise_irq(adc_in, (uint32_t)mv);
}

static int trace_pin(const char *spec, int pin)
{
    if (strlen(spec) != 2 || spec[0] < 'B' || spec[0] > 'D' || spec[1] < '0' || spec[1] > '7') {
        fprintf(stderr, "simavr_pin_trace: `%s` is not a pin like D7\n", spec);
        return -1;
    }
    avr_irq_t *irq = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(spec[0]), spec[1] - '0');
    if (irq == NULL) {
        fprintf(stderr, "simavr_pin_trace: no port %c\n", spec[0]);
        return -1;
    }
    avr_irq_register_notify(irq, pin_changed, (void *)(intptr_t)pin);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: %s FIRMWARE.elf PORTBIT_A PORTBIT_B ADC_CHANNEL < millivolts\n", argv[0]);
        return 2;
    }
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw) != 0) {
        fprintf(stderr, "simavr_pin_trace: cannot read %s\n", argv[1]);
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (avr == NULL) {
        fprintf(stderr, "simavr_pin_trace: simavr has no atmega328p\n");
        return 2;
    }
    avr_init(avr);
    avr->log = 0;
    avr_load_firmware(avr, &fw);
    avr->frequency = 16000000;
    avr->vcc = avr->avcc = avr->aref = 5000;

    if (trace_pin(argv[2], 0) != 0 || trace_pin(argv[3], 1) != 0) {
        return 2;
    }
    const int channel = atoi(argv[4]);
    adc_in = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + channel);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_OUT_TRIGGER), conversion_started, NULL);

    while (!done) {
        const int state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "simavr_pin_trace: the firmware stopped (%s)\n", state == cpu_Done ? "done" : "crashed");
            return 1;
        }
        if (avr->cycle - last_conversion > SILENCE_CYCLES) {
            fprintf(stderr, "simavr_pin_trace: no ADC conversion for %llu cycles\n", SILENCE_CYCLES);
            return 1;
        }
    }
    printf("E %llu\n", (unsigned long long)avr->cycle);
    return 0;
}
