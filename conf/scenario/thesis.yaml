# @package _global_
# The thesis's arena (Table 4.1): walls only, no obstacles. The default scenario; its
# results are the thesis scenario's, bit for bit (tests/test_scenarios.py).
scenario:
  name: thesis
  segments: []
  boxes: []
  discs: []
