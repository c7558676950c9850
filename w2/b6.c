#include <avr/io.h>
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include "vsat_board.h"
void __vector_26(void);
extern volatile uint16_t prof_max[8];
volatile uint16_t results[10];
int main(void){
  vsat_board_init();
  ETIMSK = 0;
  TCCR1A=0; TCCR1B=_BV(CS10); ICR1 = 0xFFFF;
  vsat_command.target_counts = 4000; vsat_command.mode = 0; vsat_command.seq = 1;
  for (uint16_t i = 0; i < 1500; i++) { cli(); __vector_26(); }
  for (uint8_t i = 0; i < 6; i++) results[i] = prof_max[i];
  cli(); sleep_enable(); sleep_cpu();
  for(;;);
}
