/* The host link: USART2 on the ST-Link's virtual COM port, 921600 baud 8N1.
 *
 * Transmit: a 4 KiB ring (the core's EYES_TX_BUFFER_BYTES) drained by DMA1 channel 7, one
 * contiguous run at a time; the DMA's transfer-complete interrupt starts the next run, so the
 * CPU never waits on the UART. The core never queues more than fits (it checks the backlog).
 * A transfer error restarts the DMA from the first byte not moved.
 * Receive: the RXNE interrupt puts each byte in a 512-byte ring the main loop drains; an
 * overrun is cleared and the lost bytes show up as a bad frame, which the protocol survives. */
#include "board.h"
#include "eyes/config.h"
#include "stm32l476.h"

#define TX_SIZE EYES_TX_BUFFER_BYTES
#define RX_SIZE 512u
#define DMA_CH 7u
#define DMA_REQUEST_USART2_TX 2u

static uint8_t tx_ring[TX_SIZE];
static volatile size_t tx_head, tx_tail; /* head: next free; tail: next to send */
static volatile size_t tx_running;       /* bytes of the run the DMA is sending */
static uint8_t rx_ring[RX_SIZE];
static volatile size_t rx_head, rx_tail;

void host_uart_init(void)
{
    RCC_APB1ENR1 |= RCC_APB1ENR1_USART2EN;
    RCC_AHB1ENR |= RCC_AHB1ENR_DMA1EN;
    gpio_af(GPIOA, 2, 7u);
    gpio_af(GPIOA, 3, 7u);
    USART_BRR(USART2) = (SYSCLK_HZ + HOST_BAUD / 2u) / HOST_BAUD; /* 87: 0.2 % off */
    USART_CR3(USART2) = USART_CR3_DMAT;
    USART_CR1(USART2) = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    DMA1_CSELR = (DMA1_CSELR & ~(0xFu << 24)) | (DMA_REQUEST_USART2_TX << 24);
    DMA1_CPAR(DMA_CH) = USART2 + 0x28u; /* TDR */
    nvic_enable(IRQ_DMA1_CH7);
    nvic_enable(IRQ_USART2);
}

/* Starts the DMA on the next contiguous run of the ring, if it is idle (interrupts off or
 * from the DMA interrupt). */
static void tx_kick(void)
{
    if (tx_running || tx_head == tx_tail) {
        return;
    }
    size_t end = tx_head > tx_tail ? tx_head : TX_SIZE;
    tx_running = end - tx_tail;
    DMA1_CCR(DMA_CH) = 0;
    DMA1_CMAR(DMA_CH) = (uint32_t)(uintptr_t)&tx_ring[tx_tail];
    DMA1_CNDTR(DMA_CH) = (uint32_t)tx_running;
    DMA1_IFCR = DMA_IFCR_ALL(DMA_CH);
    DMA1_CCR(DMA_CH) = DMA_CCR_MINC | DMA_CCR_DIR | DMA_CCR_TCIE | DMA_CCR_TEIE | DMA_CCR_EN;
}

/* Transfer complete: the run is out, start the next. Transfer error (the hardware has
 * disabled the channel): what CNDTR says was moved is out, the rest is sent again. */
void DMA1_Channel7_IRQHandler(void)
{
    uint32_t isr = DMA1_ISR;
    if (isr & DMA_ISR_TEIF(DMA_CH)) {
        DMA1_IFCR = DMA_IFCR_ALL(DMA_CH);
        size_t moved = tx_running - (size_t)DMA1_CNDTR(DMA_CH);
        tx_tail = (tx_tail + moved) % TX_SIZE;
        tx_running = 0;
        tx_kick();
    } else if (isr & DMA_ISR_TCIF(DMA_CH)) {
        DMA1_IFCR = DMA_IFCR_ALL(DMA_CH);
        tx_tail = (tx_tail + tx_running) % TX_SIZE;
        tx_running = 0;
        tx_kick();
    }
}

size_t host_uart_backlog(void)
{
    return (tx_head + TX_SIZE - tx_tail) % TX_SIZE;
}

/* The main loop is the only writer of tx_head and the DMA interrupt the only writer of
 * tx_tail, so the copy runs with interrupts on (a whole frame copied with them off took
 * longer than a byte time of USART1 and USART2, which have no FIFO); only starting the DMA
 * is done with them off, a few instructions. */
void host_uart_write(const uint8_t *data, size_t length)
{
    size_t room = TX_SIZE - 1u - host_uart_backlog();
    if (length > room) {
        length = room; /* the core checks the backlog first: never reached */
    }
    size_t head = tx_head;
    for (size_t i = 0; i < length; i++) {
        tx_ring[head] = data[i];
        head = (head + 1u) % TX_SIZE;
    }
    tx_head = head;
    __asm volatile("cpsid i" ::: "memory");
    tx_kick();
    __asm volatile("cpsie i" ::: "memory");
}

void USART2_IRQHandler(void)
{
    uint32_t isr = USART_ISR(USART2);
    if (isr & USART_ISR_ORE) {
        USART_ICR(USART2) = USART_ISR_ORE;
    }
    if (isr & USART_ISR_RXNE) {
        uint8_t byte = (uint8_t)USART_RDR(USART2);
        size_t next = (rx_head + 1u) % RX_SIZE;
        if (next != rx_tail) {
            rx_ring[rx_head] = byte;
            rx_head = next;
        }
    }
}

size_t host_uart_read(uint8_t *out, size_t capacity)
{
    size_t n = 0;
    while (n < capacity && rx_tail != rx_head) {
        out[n++] = rx_ring[rx_tail];
        rx_tail = (rx_tail + 1u) % RX_SIZE;
    }
    return n;
}
