/*
 * pil_harness.c - processor-in-the-loop harness of vsatctl (host only, links libsimavr).
 *
 * Runs the firmware ELF (built with -mmcu=atmega64) on simavr's atmega128 core: the same AVR
 * core and the same I/O map (SPI, Timer1, Timer3, PORTB at the same addresses) with twice the
 * flash.  The harness is the position ADC on the SPI bus (it answers the 16-bit frame with the
 * count the caller gives for this period) and reads the motor command from the Timer1 compare
 * register OCR1A and the DIR pin PB6.  It times the control interrupt from its entry to its
 * reti and records the lowest stack pointer.  USART0 is bridged to two byte rings (host ->
 * firmware, paced by simavr's XON/XOFF so that no byte is dropped; firmware -> host).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "avr_ioport.h"
#include "avr_spi.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_interrupts.h"
#include "sim_irq.h"

/* ATmega64 = ATmega128 data-space addresses (I/O address + 0x20, datasheet register map) */
#define ADDR_OCR1AL 0x4A
#define ADDR_OCR1AH 0x4B
#define ADDR_PORTB 0x38
#define ADDR_SPL 0x5D
#define ADDR_SPH 0x5E
#define DIR_BIT 6
#define UART_RING 8192u /* host-side rings, bytes (a power of two) */
#define ADDR_SPCR 0x2D
#define ADDR_SPSR 0x2E
#define ADDR_SPDR 0x2F
#define ADDR_MCUCSR 0x54

typedef struct {
    avr_t *avr;
    avr_irq_t *spi_in;
    uint16_t counts;    /* the sensor value of this period */
    uint8_t frame_byte; /* byte index within the SPI frame */
    uint64_t isr_entry;
    uint64_t isr_last_entry; /* cycle of the last completed control interrupt's entry */
    uint32_t isr_cycles; /* the last control interrupt, entry to reti */
    uint32_t isr_done;   /* control interrupts completed */
    uint16_t sp_min;
    avr_irq_t *uart_in;
    uint8_t xoff;
    uint8_t in_buf[UART_RING];
    uint32_t in_head, in_tail;
    uint8_t out_buf[UART_RING];
    uint32_t out_head, out_tail;
    uint32_t out_dropped;
    void *spi_io; /* simavr's SPI module (the parameter of its transfer-complete timer) */
} pil_t;

static void no_sleep(avr_t *avr, avr_cycle_count_t how_long)
{
    (void)avr;
    (void)how_long; /* emulated time advances; wall time does not wait */
}

static void on_chip_select(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    if (value == 0) {
        ((pil_t *)param)->frame_byte = 0;
    }
}

/* simavr 1.6 completes every SPI byte after a fixed 100 us (1600 cycles at 16 MHz) whatever
 * the SPI clock; the ATmega64 takes 8 SCK periods (128 cycles at F_CPU/16).  After each SPDR
 * write (simavr's own handler has scheduled its timer), move that timer to the byte's real
 * duration, so the control interrupt is timed as on the chip. */
static void on_spdr_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    static const uint8_t div[4] = {4, 16, 64, 128};
    pil_t *h = (pil_t *)param;
    avr_cycle_timer_slot_p t;
    uint8_t spcr = avr->data[ADDR_SPCR];
    uint32_t cycles = 8u * div[spcr & 3u] / ((avr->data[ADDR_SPSR] & 1u) ? 2u : 1u);

    (void)addr;
    (void)v;
    if (!(spcr & 0x40u) || !(spcr & 0x10u)) { /* SPE and MSTR: a master transfer started */
        return;
    }
    for (t = avr->cycle_timers.timer; t != NULL; t = t->next) {
        if (t->param == h->spi_io && t->when > avr->cycle) {
            avr_cycle_timer_t fn = t->timer;
            avr_cycle_timer_cancel(avr, fn, h->spi_io);
            avr_cycle_timer_register(avr, cycles, fn, h->spi_io);
            return;
        }
    }
}

static void on_spi_byte(struct avr_irq_t *irq, uint32_t value, void *param)
{
    pil_t *h = (pil_t *)param;
    uint8_t reply = (h->frame_byte == 0) ? (uint8_t)(h->counts >> 8) : (uint8_t)(h->counts & 0xFF);

    (void)irq;
    (void)value;
    h->frame_byte++;
    avr_raise_irq(h->spi_in, reply);
}

static void on_isr(struct avr_irq_t *irq, uint32_t value, void *param)
{
    pil_t *h = (pil_t *)param;

    (void)irq;
    if (value) {
        h->isr_entry = h->avr->cycle;
    } else {
        h->isr_cycles = (uint32_t)(h->avr->cycle - h->isr_entry);
        h->isr_last_entry = h->isr_entry;
        h->isr_done++;
    }
}

static void uart_feed(pil_t *h)
{
    while (!h->xoff && h->in_tail != h->in_head) {
        uint8_t c = h->in_buf[h->in_tail % UART_RING];
        h->in_tail++;
        avr_raise_irq(h->uart_in, c);
    }
}

static void on_uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    pil_t *h = (pil_t *)param;

    (void)irq;
    if (h->out_head - h->out_tail >= UART_RING) {
        h->out_dropped++;
        return;
    }
    h->out_buf[h->out_head % UART_RING] = (uint8_t)value;
    h->out_head++;
}

static void on_uart_xon(struct avr_irq_t *irq, uint32_t value, void *param)
{
    pil_t *h = (pil_t *)param;

    (void)irq;
    (void)value;
    h->xoff = 0;
    uart_feed(h);
}

static void on_uart_xoff(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    ((pil_t *)param)->xoff = 1;
}

/* Queue bytes for the firmware's USART0; returns how many fitted in the ring. */
uint32_t pil_uart_write(pil_t *h, const uint8_t *data, uint32_t n)
{
    uint32_t i;

    for (i = 0; i < n && h->in_head - h->in_tail < UART_RING; i++) {
        h->in_buf[h->in_head % UART_RING] = data[i];
        h->in_head++;
    }
    uart_feed(h);
    return i;
}

/* Bytes the firmware sent; returns how many were copied. */
uint32_t pil_uart_read(pil_t *h, uint8_t *data, uint32_t max)
{
    uint32_t n = 0;

    while (n < max && h->out_tail != h->out_head) {
        data[n++] = h->out_buf[h->out_tail % UART_RING];
        h->out_tail++;
    }
    return n;
}

/* Bytes still waiting for the firmware to take them. */
uint32_t pil_uart_backlog(const pil_t *h)
{
    return h->in_head - h->in_tail;
}

static void track_sp(pil_t *h)
{
    uint16_t sp = (uint16_t)(h->avr->data[ADDR_SPL] | (h->avr->data[ADDR_SPH] << 8));
    if (sp < h->sp_min) {
        h->sp_min = sp;
    }
}

/* Load the ELF; 0 on failure (a message in err).  simavr's start-up chatter goes to
 * /dev/null so that the caller's stdout stays clean. */
pil_t *pil_open(const char *elf, uint32_t frequency, uint8_t vector, char *err, size_t errlen)
{
    elf_firmware_t fw;
    pil_t *h = calloc(1, sizeof *h);
    int saved = dup(1);
    FILE *devnull = fopen("/dev/null", "w");
    avr_irq_t *irq;

    if (h == NULL) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    fflush(stdout);
    if (devnull != NULL) {
        dup2(fileno(devnull), 1);
    }
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) {
        snprintf(err, errlen, "cannot read %s", elf);
        goto fail;
    }
    h->avr = avr_make_mcu_by_name("atmega128");
    if (h->avr == NULL) {
        snprintf(err, errlen, "simavr has no atmega128 core");
        goto fail;
    }
    avr_init(h->avr);
    avr_load_firmware(h->avr, &fw);
    h->avr->frequency = frequency;
    h->avr->sleep = no_sleep;
    h->avr->log = 0;
    h->sp_min = 0xFFFF;
    h->spi_in = avr_io_getirq(h->avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(h->avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_OUTPUT),
                            on_spi_byte, h);
    avr_irq_register_notify(avr_io_getirq(h->avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 0),
                            on_chip_select, h);
    for (struct avr_io_t *io = h->avr->io_port; io != NULL; io = io->next) {
        if (io->kind != NULL && strcmp(io->kind, "spi") == 0) {
            h->spi_io = io;
        }
    }
    if (h->spi_io != NULL) {
        avr_register_io_write(h->avr, ADDR_SPDR, on_spdr_write, h);
    }
    {
        uint32_t f = 0;
        avr_ioctl(h->avr, AVR_IOCTL_UART_GET_FLAGS('0'), &f);
        f &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
        avr_ioctl(h->avr, AVR_IOCTL_UART_SET_FLAGS('0'), &f);
    }
    h->uart_in = avr_io_getirq(h->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    if (h->uart_in != NULL) {
        avr_irq_register_notify(
            avr_io_getirq(h->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_uart_out, h);
        avr_irq_register_notify(
            avr_io_getirq(h->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_uart_xon, h);
        avr_irq_register_notify(
            avr_io_getirq(h->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_uart_xoff,
            h);
    }
    irq = avr_get_interrupt_irq(h->avr, vector);
    if (irq == NULL || h->spi_in == NULL || h->uart_in == NULL) {
        snprintf(err, errlen, "simavr atmega128 core lacks the SPI, USART0 or vector %u", vector);
        goto fail;
    }
    avr_irq_register_notify(irq + AVR_INT_IRQ_RUNNING, on_isr, h);
    fflush(stdout);
    dup2(saved, 1);
    close(saved);
    if (devnull != NULL) {
        fclose(devnull);
    }
    return h;
fail:
    fflush(stdout);
    dup2(saved, 1);
    close(saved);
    if (devnull != NULL) {
        fclose(devnull);
    }
    free(h);
    return NULL;
}

/* Run until the firmware first sleeps (start-up done, RAM initialised); -1 if it never does. */
int pil_boot(pil_t *h, uint64_t max_cycles)
{
    uint64_t end = h->avr->cycle + max_cycles;
    while (h->avr->cycle < end) {
        int state = avr_run(h->avr);
        track_sp(h);
        if (state == cpu_Sleeping) {
            return 0;
        }
        if (state == cpu_Done || state == cpu_Crashed) {
            return -1;
        }
    }
    return -1;
}

void pil_read(const pil_t *h, uint16_t addr, uint8_t *data, uint16_t n)
{
    memcpy(data, h->avr->data + addr, n);
}

void pil_write(pil_t *h, uint16_t addr, const uint8_t *data, uint16_t n)
{
    memcpy(h->avr->data + addr, data, n);
}

/* One control period: the sensor answers with counts until the control interrupt has run
 * once; then the motor command.  0 on success, -1 if the firmware stopped, -2 if no
 * interrupt came within max_cycles. */
int pil_period(pil_t *h, uint16_t counts, int16_t *u, uint32_t *isr_cycles, uint64_t max_cycles)
{
    uint32_t want = h->isr_done + 1;
    uint64_t end = h->avr->cycle + max_cycles;
    uint16_t duty;

    h->counts = counts;
    while (h->isr_done < want) {
        int state = avr_run(h->avr);
        track_sp(h);
        if (state == cpu_Done || state == cpu_Crashed) {
            return -1;
        }
        if (h->avr->cycle > end) {
            return -2;
        }
    }
    duty = (uint16_t)(h->avr->data[ADDR_OCR1AL] | (h->avr->data[ADDR_OCR1AH] << 8));
    *u = (h->avr->data[ADDR_PORTB] & (1u << DIR_BIT)) ? (int16_t)duty : (int16_t)-duty;
    *isr_cycles = h->isr_cycles;
    return 0;
}

/* The motor command the pins give now (OCR1A, DIR). */
int16_t pil_drive(const pil_t *h)
{
    uint16_t duty = (uint16_t)(h->avr->data[ADDR_OCR1AL] | (h->avr->data[ADDR_OCR1AH] << 8));
    return (h->avr->data[ADDR_PORTB] & (1u << DIR_BIT)) ? (int16_t)duty : (int16_t)-duty;
}

/* Run max_cycles with the sensor answering counts, whether or not the control interrupt runs
 * (a hung firmware, a watchdog reset); returns the control interrupts completed meanwhile,
 * or -1 if the firmware stopped. */
int64_t pil_run(pil_t *h, uint16_t counts, uint64_t max_cycles)
{
    uint64_t end = h->avr->cycle + max_cycles;
    uint32_t done = h->isr_done;

    h->counts = counts;
    while (h->avr->cycle < end) {
        int state = avr_run(h->avr);
        track_sp(h);
        if (state == cpu_Done || state == cpu_Crashed) {
            return -1;
        }
    }
    return (int64_t)(h->isr_done - done);
}

/* A reset of the MCU with these MCUCSR flags set (a brown-out: 0x04), as the supply's
 * supervisor would give it; the firmware boots again and reads them. */
void pil_reset(pil_t *h, uint8_t mcucsr)
{
    avr_reset(h->avr);
    h->avr->data[ADDR_MCUCSR] |= mcucsr;
}

uint64_t pil_isr_entry(const pil_t *h)
{
    return h->isr_last_entry;
}

uint16_t pil_sp_min(const pil_t *h)
{
    return h->sp_min;
}

uint64_t pil_cycle(const pil_t *h)
{
    return h->avr->cycle;
}

void pil_close(pil_t *h)
{
    if (h != NULL) {
        avr_terminate(h->avr);
        free(h);
    }
}
