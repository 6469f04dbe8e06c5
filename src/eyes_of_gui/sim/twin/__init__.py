"""The board twin: the unchanged NUCLEO-L476RG image on an emulated STM32L476 with its parts.

``machine`` is the Cortex-M4 (unicorn) with the NVIC and virtual time, the peripheral models
are one module each (``clocks``, ``flash``, ``gpio``, ``usart``, ``dma``, ``timers``, their
registers in ``stm32l476``), ``board`` wires them as the NUCLEO is wired.
"""
