/*
 * firmware_host.c - drives the generated F2812 firmware in host mode (-DRIP_HOST): start-up,
 * then one timer interrupt per line of stdin. Each line gives the raw 12-bit ADC reading of the
 * first channel (and, if the model has an encoder, the QEP counter value); each output line is
 * "ACTRA CMPR1 CMPR2 CMPR3 SCITXBUF".
 */
#include <stdio.h>

#include "rip_f281x_regs.h"
#include "rip_firmware.h"

int main(void)
{
    unsigned long adc = 0;
    unsigned long qep = 0;
    char line[64];
    rip_host_hw_reset();
    rip_firmware_init();
    if (PieVectTable.TINT0 != &rip_timer0_isr || EvaRegs.T1PR == 0u || CpuTimer0Regs.TCR.bit.TIE != 1u) {
        fprintf(stderr, "start-up did not set up the timer interrupt and the PWM timer\n");
        return 1;
    }
    while (fgets(line, sizeof line, stdin) != NULL) {
        int n = sscanf(line, "%lu %lu", &adc, &qep);
        if (n < 1) {
            continue;
        }
        AdcRegs.ADCRESULT0 = (uint16_t)(adc << 4);
        EvaRegs.T2CNT = (uint16_t)qep;
        PieVectTable.TINT0();
        printf("%u %u %u %u %u\n", (unsigned)EvaRegs.ACTRA.all, (unsigned)EvaRegs.CMPR1, (unsigned)EvaRegs.CMPR2,
               (unsigned)EvaRegs.CMPR3, (unsigned)SciaRegs.SCITXBUF);
    }
    return 0;
}
