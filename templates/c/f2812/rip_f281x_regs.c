/*
 * rip_f281x_regs.c - the register blocks declared in rip_f281x_regs.h.
 *
 * Target (TI cl2000): each block is an uninitialised object placed by
 *   #pragma DATA_SECTION into a section of its own; F2812.cmd maps each
 *   section onto its peripheral frame, so `AdcRegs` *is* the ADC at 0x7100.
 *   Under the COFF ABI uninitialised globals get no .cinit record, so the
 *   start-up code never writes to the peripherals. (EABI zero-initialises
 *   them, and a write of 0 to WDCR resets the chip: rip_f281x_regs.h stops
 *   an EABI build with #error.) The boot-to-flash entry point is
 *   rip_codestart.asm.
 *
 * Host (-DRIP_HOST): the blocks are plain zero-initialised objects, so a test
 *   harness can write inputs, run the firmware's ISR and read the outputs.
 */
#include "rip_f281x_regs.h"

#if defined(RIP_HOST)

/* ------------------------------------------------------------------------ */
/* Host: ordinary objects standing in for the peripherals.                   */
/* ------------------------------------------------------------------------ */

volatile struct ADC_REGS       AdcRegs;
volatile struct EVA_REGS       EvaRegs;
volatile struct GPIO_MUX_REGS  GpioMuxRegs;
volatile struct GPIO_DATA_REGS GpioDataRegs;
volatile struct SYS_CTRL_REGS  SysCtrlRegs;
volatile struct FLASH_REGS     FlashRegs;
volatile struct CPUTIMER_REGS  CpuTimer0Regs;
volatile struct PIE_CTRL_REGS  PieCtrlRegs;
struct PIE_VECT_TABLE          PieVectTable;
volatile struct SCI_REGS       SciaRegs;

volatile uint16_t IER;
volatile uint16_t IFR;

uint16_t rip_host_ramfuncs[1];

void rip_host_hw_reset(void)
{
    /* Objects with static storage and no initialiser are all-zero (null
     * pointers in the vector table); whole-struct assignment copies them. */
    static const struct ADC_REGS       adc_zero;
    static const struct EVA_REGS       eva_zero;
    static const struct GPIO_MUX_REGS  gpio_mux_zero;
    static const struct GPIO_DATA_REGS gpio_data_zero;
    static const struct SYS_CTRL_REGS  sys_ctrl_zero;
    static const struct FLASH_REGS     flash_zero;
    static const struct CPUTIMER_REGS  cpu_timer_zero;
    static const struct PIE_CTRL_REGS  pie_ctrl_zero;
    static const struct PIE_VECT_TABLE pie_vect_zero;
    static const struct SCI_REGS       sci_zero;

    AdcRegs       = adc_zero;
    EvaRegs       = eva_zero;
    GpioMuxRegs   = gpio_mux_zero;
    GpioDataRegs  = gpio_data_zero;
    SysCtrlRegs   = sys_ctrl_zero;
    FlashRegs     = flash_zero;
    CpuTimer0Regs = cpu_timer_zero;
    PieCtrlRegs   = pie_ctrl_zero;
    PieVectTable  = pie_vect_zero;
    SciaRegs      = sci_zero;
    IER = 0u;
    IFR = 0u;
    rip_host_ramfuncs[0] = 0u;
}

#else /* target: TI cl2000 */

/* ------------------------------------------------------------------------ */
/* Target: one linker section per peripheral frame (see F2812.cmd).          */
/* ------------------------------------------------------------------------ */

#pragma DATA_SECTION(AdcRegs, "AdcRegsFile");
volatile struct ADC_REGS AdcRegs;

#pragma DATA_SECTION(EvaRegs, "EvaRegsFile");
volatile struct EVA_REGS EvaRegs;

#pragma DATA_SECTION(GpioMuxRegs, "GpioMuxRegsFile");
volatile struct GPIO_MUX_REGS GpioMuxRegs;

#pragma DATA_SECTION(GpioDataRegs, "GpioDataRegsFile");
volatile struct GPIO_DATA_REGS GpioDataRegs;

#pragma DATA_SECTION(SysCtrlRegs, "SysCtrlRegsFile");
volatile struct SYS_CTRL_REGS SysCtrlRegs;

#pragma DATA_SECTION(FlashRegs, "FlashRegsFile");
volatile struct FLASH_REGS FlashRegs;

#pragma DATA_SECTION(CpuTimer0Regs, "CpuTimer0RegsFile");
volatile struct CPUTIMER_REGS CpuTimer0Regs;

#pragma DATA_SECTION(PieCtrlRegs, "PieCtrlRegsFile");
volatile struct PIE_CTRL_REGS PieCtrlRegs;

#pragma DATA_SECTION(PieVectTable, "PieVectTableFile");
struct PIE_VECT_TABLE PieVectTable;

#pragma DATA_SECTION(SciaRegs, "SciaRegsFile");
volatile struct SCI_REGS SciaRegs;

#endif /* RIP_HOST */
