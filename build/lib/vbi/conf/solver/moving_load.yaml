defaults:
  - /base/newmark@_here_
  - _self_

name: moving_load
