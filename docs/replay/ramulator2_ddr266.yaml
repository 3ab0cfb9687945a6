# Ramulator 2 configuration matching vpsim's board memory with part DDR-266-75E (docs/memory.md,
# "Replaying traces in DRAMsim3 and Ramulator 2"): 8 channels of one x16 device, 4 banks,
# 8192 rows, 1024 columns (512 Mb, 64 MiB per channel), BL8, open page, FR-FCFS.
# Ramulator 2 has no DDR1 model: its DDR3 model with the DDR1 timings of
# ../shared/docs/MEMORY_NOTES.md (cycles at tCK; rate 266 MT/s).
# Trace: vpsim render ... --mode cycle --mem-trace t.trace --mem-trace-map linear
#        --mem-trace-format ramulator2 (LD/ST lines, no time stamps).
Frontend:
  impl: LoadStoreTrace
  path: vpsim.trace
  clock_ratio: 1

MemorySystem:
  impl: GenericDRAM
  clock_ratio: 1
  DRAM:
    impl: DDR3
    org:
      channel_width: 16
      dq: 16
      density: 512
      channel: 8
      rank: 1
      bank: 4
      row: 8192
      column: 1024
    timing:
      rate: 266
      nBL: 4
      nCL: 2
      nRCD: 2
      nRP: 2
      nRAS: 6
      nRC: 8
      nWR: 2
      nRTP: 4        # DDR1: read to precharge is BL/2 clocks after READ
      nCWL: 1
      nCCD: 1
      nRRD: 2
      nWTR: 1
      nFAW: 8        # DDR1 has no tFAW: 4 x nRRD never binds
      nRFC: 10
      nREFI: 1040
      nCS: 1
  Controller:
    impl: Generic
    Scheduler:
      impl: FRFCFS
    RefreshManager:
      impl: AllBank
    RowPolicy:
      impl: OpenRowPolicy
    plugins:
  AddrMapper:
    impl: RoBaRaCoCh    # from the LSB after the 16-byte burst: channel, column-high, rank, bank, row
