; The drawer example (goal.g and expect.g) as a PDDL problem file, pyperplan style.
; `neurosym solve` plans for its :goal; `neurosym check` tests its :init facts.
(define (problem drawer-tidy)
  (:domain TABLETOP)
  (:objects cabinet - support
            drawer_left drawer_right - container
            blue_chips pink_chips - chip
            mesh_049 - mesh)
  (:INIT (ON blue_chips cabinet)
         (LEFT blue_chips mesh_049)
         (NOT (INSIDE blue_chips drawer_left)))
  (:goal (AND (INSIDE blue_chips drawer_left))))
