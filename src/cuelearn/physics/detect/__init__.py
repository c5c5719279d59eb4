"""Next-event times: when a ball meets another ball, a cushion, a jaw or a pocket.

Each detector takes the current position polynomials of the bodies involved
(``motion.trajectory``) and the interval over which they are valid, builds the
distance polynomial and asks ``roots.first_descending_root`` for the first
time it reaches contact. Bodies already in contact count only when they are
approaching, so a resting contact (a rack, a ball against a cushion) never
produces an endless stream of zero-time events.
"""
