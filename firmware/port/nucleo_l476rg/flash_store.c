/* The parameter record in the last flash page (bank 2, page 255, 0x080F F800, 2 KB).
 *
 * The page holds one record: a 32-bit length, then the core's bytes (eyes/port.h's flash
 * calls; the core adds its own magic and CRC inside them), written as 64-bit double words
 * after a page erase (RM0351 3.3.6-3.3.7). A blank page (length 0xFFFFFFFF) reads as no
 * record. Wear: each STORE erases the page once; the L476's flash is rated for 10 000 cycles,
 * so a user who stores ten times a day has years before it wears. The erase stalls reads from
 * bank 2 only; the program runs from bank 1, so acquisition goes on (the answer waits).
 * Before the first operation the status flags left from earlier are cleared: a virgin part
 * leaves its first power-on with OPTVERR set, and an erase started with any error flag set
 * fails with PGSERR (RM0351 3.3.8). The data cache is off during erase and program and reset
 * after (RM0351 3.3.4: it could keep the page's old contents). */
#include "board.h"
#include "stm32l476.h"

#define PAGE ((const volatile uint8_t *)(uintptr_t)PARAMS_PAGE_ADDRESS)
#define PAGE_BYTES 2048u
#define BANK2_PAGE 255u

static int wait_ready(void)
{
    while (FLASH_SR & FLASH_SR_BSY) {
    }
    uint32_t errors = FLASH_SR & FLASH_SR_ERRORS;
    FLASH_SR = errors | FLASH_SR_EOP;
    return errors ? -1 : 0;
}

int flash_store_read(uint8_t *buf, size_t capacity)
{
    uint32_t length = *(const volatile uint32_t *)(uintptr_t)PARAMS_PAGE_ADDRESS;
    if (length == 0xFFFFFFFFu) {
        return 0;
    }
    if (length > capacity || length > PAGE_BYTES - 8u) {
        return -1;
    }
    for (uint32_t i = 0; i < length; i++) {
        buf[i] = PAGE[8u + i];
    }
    return (int)length;
}

static int program_double_word(uint32_t offset, uint32_t low, uint32_t high)
{
    volatile uint32_t *target = (volatile uint32_t *)(uintptr_t)(PARAMS_PAGE_ADDRESS + offset);
    FLASH_CR |= FLASH_CR_PG;
    target[0] = low;
    target[1] = high;
    int result = wait_ready();
    FLASH_CR &= ~FLASH_CR_PG;
    return result;
}

int flash_store_write(const uint8_t *buf, size_t length)
{
    if (length > PAGE_BYTES - 8u) {
        return -1;
    }
    FLASH_KEYR = FLASH_KEY1;
    FLASH_KEYR = FLASH_KEY2;
    while (FLASH_SR & FLASH_SR_BSY) {
    }
    FLASH_SR = FLASH_SR_ERRORS | FLASH_SR_EOP; /* stale flags, OPTVERR of a virgin part */
    uint32_t acr = FLASH_ACR;
    FLASH_ACR = acr & ~FLASH_ACR_DCEN;
    FLASH_CR = FLASH_CR_PER | FLASH_CR_BKER | FLASH_CR_PNB(BANK2_PAGE);
    FLASH_CR |= FLASH_CR_STRT;
    int result = wait_ready();
    FLASH_CR = 0;
    if (result == 0) {
        result = program_double_word(0, (uint32_t)length, 0xFFFFFFFFu);
    }
    for (size_t offset = 0; result == 0 && offset < length; offset += 8u) {
        uint32_t words[2] = {0xFFFFFFFFu, 0xFFFFFFFFu};
        size_t chunk = length - offset < 8u ? length - offset : 8u;
        memcpy(words, buf + offset, chunk);
        result = program_double_word((uint32_t)(8u + offset), words[0], words[1]);
    }
    FLASH_CR = FLASH_CR_LOCK;
    if (acr & FLASH_ACR_DCEN) {
        FLASH_ACR = (acr & ~FLASH_ACR_DCEN) | FLASH_ACR_DCRST;
        FLASH_ACR = acr & ~FLASH_ACR_DCEN;
        FLASH_ACR = acr;
    }
    return result;
}
