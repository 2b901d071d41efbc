; The table example (goal.g and expect.g) as a PDDL problem file, pyperplan style.
; `neurosym solve` plans for its :goal; `neurosym check` tests its :init facts.
(define (problem table-tidy)
  (:domain TABLETOP)
  (:objects table low_table - support
            bin - container
            pink_can yellow_can white_can - cylinder)
  (:INIT (ON pink_can table)
         (ON yellow_can table)
         (ON white_can low_table)
         (NOT (INSIDE pink_can bin)))
  (:goal (AND (INSIDE pink_can bin))))
