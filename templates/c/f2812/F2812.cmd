/*
 * F2812.cmd - linker command file for rip firmware on the TMS320F2812
 * (eZdsp F2812), built with TI cl2000 in Code Composer Studio, COFF ABI.
 *
 * Boot to flash: the program is stored in flash and starts from BEGIN
 * (0x3F7FF6) through the `codestart` branch in rip_codestart.asm, which
 * disables the watchdog before the C run-time (_c_int00). Time-critical
 * code (the flash wait-state set-up, which may not run from flash) goes in
 * `ramfuncs`: loaded into flash, copied to L0 SARAM by the firmware at start-up
 * using _RamfuncsLoadStart/_RamfuncsLoadEnd/_RamfuncsRunStart.
 *
 * Addresses from SPRS174 (TMS320F281x data manual, "Memory Map") and the
 * register frame tables of SPRU060 (ADC), SPRU065 (EV), SPRU078 (system
 * control, PIE, CPU timers, GPIO, flash) and SPRU051 (SCI). All addresses
 * and lengths are in 16-bit words. PAGE 0 is program space, PAGE 1 data
 * space; on the C28x they are the same physical memory, so no block is
 * listed on both pages.
 *
 * Link with the large-memory-model run-time library (rts2800_ml.lib), e.g.
 * in the CCS project options, together with this file.
 */

-stack 0x0300   /* words; .stack must lie in the low 64K (M0/M1)          */
-heap  0x0100   /* words, in H0 (.esysmem) as TI's F2812.cmd has it; unused */

MEMORY
{
PAGE 0:    /* program memory */
   L0SARAM    : origin = 0x008000, length = 0x001000   /* L0 SARAM, 4K: ramfuncs run here */
   OTP        : origin = 0x3D7800, length = 0x000400   /* one-time programmable, 1K */
   FLASHJ     : origin = 0x3D8000, length = 0x002000   /* flash sector J, 8K  */
   FLASHI     : origin = 0x3DA000, length = 0x002000   /* flash sector I, 8K  */
   FLASHH     : origin = 0x3DC000, length = 0x004000   /* flash sector H, 16K */
   FLASHG     : origin = 0x3E0000, length = 0x004000   /* flash sector G, 16K */
   FLASHF     : origin = 0x3E4000, length = 0x004000   /* flash sector F, 16K */
   FLASHE     : origin = 0x3E8000, length = 0x004000   /* flash sector E, 16K */
   FLASHD     : origin = 0x3EC000, length = 0x004000   /* flash sector D, 16K */
   FLASHC     : origin = 0x3F0000, length = 0x004000   /* flash sector C, 16K */
   FLASHB     : origin = 0x3F4000, length = 0x002000   /* flash sector B, 8K  */
   FLASHA     : origin = 0x3F6000, length = 0x001F80   /* flash sector A, 8K less the top 128 */
   CSM_RSVD   : origin = 0x3F7F80, length = 0x000076   /* sector A: keep free (0x0000 with CSM) */
   BEGIN      : origin = 0x3F7FF6, length = 0x000002   /* sector A: boot-to-flash entry */
   CSM_PWL    : origin = 0x3F7FF8, length = 0x000008   /* sector A: CSM password, 0xFFFF = open */
   BOOTROM    : origin = 0x3FF000, length = 0x000FC0   /* boot ROM (XMP/MCn = 0) */
   RESET      : origin = 0x3FFFC0, length = 0x000002   /* reset vector, in boot ROM */
   VECTORS    : origin = 0x3FFFC2, length = 0x00003E   /* CPU vectors in boot ROM (PIE used) */

PAGE 1:    /* data memory */
   M0SARAM    : origin = 0x000000, length = 0x000400   /* M0 SARAM, 1K */
   M1SARAM    : origin = 0x000400, length = 0x000400   /* M1 SARAM, 1K */
   L1SARAM    : origin = 0x009000, length = 0x001000   /* L1 SARAM, 4K */
   H0SARAM    : origin = 0x3F8000, length = 0x002000   /* H0 SARAM, 8K */

   /* Peripheral frame 0 */
   FLASH_REGS : origin = 0x000A80, length = 0x000060   /* flash/OTP control registers (8 used) */
   CPU_TIMER0 : origin = 0x000C00, length = 0x000008   /* CPU timer 0 */
   PIE_CTRL   : origin = 0x000CE0, length = 0x000020   /* PIE control registers */
   PIE_VECT   : origin = 0x000D00, length = 0x000100   /* PIE vector table, 128 x 32 bits */

   /* Peripheral frame 2 */
   SYSCTRL    : origin = 0x007010, length = 0x000020   /* system control: clocks, PLL, watchdog */
   SCIA       : origin = 0x007050, length = 0x000010   /* SCI-A */
   GPIOMUX    : origin = 0x0070C0, length = 0x000020   /* GPIO mux/direction/qualification */
   GPIODAT    : origin = 0x0070E0, length = 0x000020   /* GPIO data/set/clear/toggle */
   ADC        : origin = 0x007100, length = 0x000020   /* ADC */
   EVA        : origin = 0x007400, length = 0x000040   /* event manager A */
}

SECTIONS
{
   /* Boot and code, in flash */
   codestart  : > BEGIN,    PAGE = 0    /* LB to the watchdog disable, then _c_int00 (rip_codestart.asm) */
   .text      : > FLASHC,   PAGE = 0    /* code */
   .cinit     : > FLASHC,   PAGE = 0    /* initial values of global data */
   .pinit     : > FLASHC,   PAGE = 0    /* C++ constructor table (empty for C) */
   .switch    : > FLASHC,   PAGE = 0    /* switch jump tables */
   .econst    : > FLASHD,   PAGE = 0    /* const data (large memory model) */

   /* Loaded to flash, run from L0 SARAM; the firmware copies it at start-up */
   ramfuncs   : LOAD = FLASHD,
                RUN  = L0SARAM,
                LOAD_START(_RamfuncsLoadStart),
                LOAD_END(_RamfuncsLoadEnd),
                RUN_START(_RamfuncsRunStart),
                PAGE = 0

   /* Uninitialised data, in RAM */
   .stack     : > M1SARAM,  PAGE = 1    /* the stack pointer is 16 bits: low 64K only */
   .ebss      : > L1SARAM,  PAGE = 1    /* global and static variables */
   .esysmem   : > H0SARAM,  PAGE = 1    /* heap (malloc), as in TI's F2812.cmd */

   /* The run-time library's reset vector would go into boot ROM: not loaded */
   .reset     : > RESET,    PAGE = 0, TYPE = DSECT
   vectors    : > VECTORS,  PAGE = 0, TYPE = DSECT

   /* Register blocks (#pragma DATA_SECTION in rip_f281x_regs.c) */
   FlashRegsFile     : > FLASH_REGS, PAGE = 1
   CpuTimer0RegsFile : > CPU_TIMER0, PAGE = 1
   PieCtrlRegsFile   : > PIE_CTRL,   PAGE = 1
   PieVectTableFile  : > PIE_VECT,   PAGE = 1
   SysCtrlRegsFile   : > SYSCTRL,    PAGE = 1
   SciaRegsFile      : > SCIA,       PAGE = 1
   GpioMuxRegsFile   : > GPIOMUX,    PAGE = 1
   GpioDataRegsFile  : > GPIODAT,    PAGE = 1
   AdcRegsFile       : > ADC,        PAGE = 1
   EvaRegsFile       : > EVA,        PAGE = 1
}
