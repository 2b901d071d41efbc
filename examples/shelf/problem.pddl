; The shelf example (goal.g and expect.g) as a PDDL problem file, pyperplan style.
; `neurosym solve` plans for its :goal; `neurosym check` tests its :init facts.
(define (problem shelf-tidy)
  (:domain TABLETOP)
  (:objects shelf_bottom shelf_middle shelf_top - support
            shelf_frame - frame
            cyan_chips - chip
            purple_box pink_box - box)
  (:INIT (ON cyan_chips shelf_top)
         (ON purple_box shelf_middle)
         (ON pink_box shelf_bottom)
         (NOT (ON cyan_chips shelf_bottom)))
  (:goal (AND (ON cyan_chips shelf_bottom))))
