"""The UART protocol between the platform's microcontroller and the PC (no Qt).

``messages`` (one frozen dataclass per message type, declared with ``wire``; the type-id
registry; re-exports ``codes``, ``params`` and ``stereo``), ``wire`` (field declarations and the
codec made from them), ``layout`` (payloads cut into named fields), ``framing`` (COBS + CRC-32
frames, ``StreamDecoder``), ``transports`` (pyserial objects opened by URL), ``ports`` (serial
port discovery), ``errors`` (one-line port errors) and ``link`` (the ``Link``: reader thread,
handshake, acknowledged commands). ``docs/protocol.md`` is the spec.
"""
