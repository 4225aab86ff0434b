/*
 * simavr_link.c - runs a generated ATmega328P firmware (main.c with rip_link.c, the firmware a
 * user flashes) on simavr with its USART0 wired to this program, for rip-codegen/tests/monitor.rs.
 *
 *   simavr_link FIRMWARE.elf MILLIVOLTS MILLISECONDS < schedule
 *
 * ADC0 reads MILLIVOLTS (AVcc = 5000 mV) at every conversion. Each line of the schedule is
 * "MS HEX": at MS ms of emulated time the bytes HEX (two digits each) go into USART0's receiver,
 * as a host on the serial line would send them. The run ends after MILLISECONDS ms.
 *
 * stdout: every byte the firmware sends, one a line, "MS HEX" (the emulated time it left, ms).
 */
#include <simavr/avr_adc.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_irq.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static avr_t *avr;
static avr_irq_t *adc_in;
static uint32_t millivolts;

static double now_ms(void)
{
    return (double)avr->cycle / 16000.0;
}

static void conversion_started(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    (void)param;
    avr_raise_irq(adc_in, millivolts);
}

static void uart_output(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    printf("%.3f %02x\n", now_ms(), (unsigned)(value & 0xFFu));
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s FIRMWARE.elf MILLIVOLTS MILLISECONDS < schedule\n", argv[0]);
        return 2;
    }
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw) != 0) {
        fprintf(stderr, "simavr_link: cannot read %s\n", argv[1]);
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (avr == NULL) {
        fprintf(stderr, "simavr_link: simavr has no atmega328p\n");
        return 2;
    }
    avr_init(avr);
    avr->log = 0;
    avr_load_firmware(avr, &fw);
    avr->frequency = 16000000;
    avr->vcc = avr->avcc = avr->aref = 5000;
    millivolts = (uint32_t)strtoul(argv[2], NULL, 10);
    const double end_ms = strtod(argv[3], NULL);

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_output, NULL);
    avr_irq_t *uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    adc_in = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_OUT_TRIGGER), conversion_started, NULL);

    char line[512];
    double next_ms = -1.0;
    char hex[512] = "";
    if (fgets(line, sizeof line, stdin) != NULL && sscanf(line, "%lf %511s", &next_ms, hex) != 2) {
        fprintf(stderr, "simavr_link: bad schedule line: %s", line);
        return 2;
    }
    while (now_ms() < end_ms) {
        const int state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "simavr_link: the firmware stopped (%s)\n", state == cpu_Done ? "done" : "crashed");
            return 1;
        }
        if (next_ms >= 0.0 && now_ms() >= next_ms) {
            /* simavr's receiver queues the bytes and delivers them at the line rate. */
            for (size_t i = 0; hex[i] != '\0' && hex[i + 1] != '\0'; i += 2) {
                const char pair[3] = {hex[i], hex[i + 1], '\0'};
                avr_raise_irq(uart_in, (uint32_t)strtoul(pair, NULL, 16));
            }
            next_ms = -1.0;
            if (fgets(line, sizeof line, stdin) != NULL && sscanf(line, "%lf %511s", &next_ms, hex) != 2) {
                fprintf(stderr, "simavr_link: bad schedule line: %s", line);
                return 2;
            }
        }
    }
    return 0;
}
