; The tabletop domain: objects on shelves, tables and in drawers, moved by
; pick-and-place and pushing.  neurosym.lang.domain.default_domain() loads it.
;
; Domain file syntax (PDDL-flavoured; ';' starts a comment; names are case-sensitive):
;
;   (define (domain NAME) SECTION ...)
;
;   (:types a b - PARENT c - PARENT ...)
;       Subtypes.  segment, movable and environment are built in: every segment
;       is a segment and exactly one of movable (kind object) or environment,
;       so each declared type descends from movable or environment.  A scene's
;       optional 'types' key names each segment's most specific type.
;
;   (:relations r1 r2 ...)
;       The learned binary classifier heads, in head order: r(a, b) is head r's
;       probability for the ordered pair (a, b).  The unary head movable(a) is
;       built in.  Exactly one :relations section.
;
;   (:derived (NAME ?a ?b - TYPE ...) FORMULA)
;       A predicate defined by a formula over its parameters ("- TYPE" types the
;       variables before it, as in PDDL; untyped ones are segments).  Goals and
;       preconditions use it like a relation; it is evaluated from the relation
;       probabilities with product logic, never learned.
;
;   (:skill NAME
;       :object (?o - TYPE)            the segment the skill acts on (movable or a subtype)
;       :support (?s - TYPE)           optional: a second, discrete argument the planner
;                                      chooses (where to put o); parameters are then
;                                      sampled over the support's extent
;       :parameters ((p LOW HIGH) ...) continuous parameters in world-frame metres,
;                                      sampled uniformly with LOW < HIGH; () for none
;       :precondition FORMULA          optional: must hold (as predicted) before trying it
;       :doc "...")                    what an executor must do; \" and \\ escape
;   Each skill has its own dynamics network; the parameter vector is in :parameters order.
;
;   FORMULA: (r ?a ?b)  (and F ...)  (or F ...)  (not F)
;            (forall (?x - TYPE) F)  (exists (?x - TYPE) F)
;   Formulas use only variables: a domain knows no scene's objects.  When a
;   quantifier's variable would name the same segment as another argument of an
;   atom (on(?x, ?a) with ?x = ?a), that binding is skipped: no relation relates
;   a segment to itself.
;
; World frame (docs/formats.md): metres, z up; the robot is at the origin looking
; along +y; furniture stands 0.3-0.9 m in front of it, up to 1 m wide and 1.3 m
; high, which the bounds below cover with some margin.

(define (domain tabletop)

  ; The types neurosym.sim writes into a scene's 'types' key.
  (:types support container frame - environment  ; shelf layers and table tops; drawers
                                                 ; and bins; a shelf's side walls and back
          box cylinder chip mesh - movable)

  ; Same order as neurosym.relations.RELATIONS.
  (:relations left right front behind above below contact inside)

  ; a rests on top of b
  (:derived (on ?a ?b) (and (above ?a ?b) (contact ?a ?b)))

  ; b carries a: a rests on it or sits in it ("share a support" in docs/formats.md)
  (:derived (supported ?a ?b) (and (contact ?a ?b) (or (above ?a ?b) (inside ?a ?b))))

  ; no object rests on top of a
  (:derived (clear ?a) (not (exists (?x - movable) (on ?x ?a))))

  ; no object is inside c
  (:derived (empty ?c) (not (exists (?x - movable) (inside ?x ?c))))

  (:skill pick_place
    :object (?o - movable)
    :support (?s - segment)
    :parameters ((x -0.6 0.6) (y 0.2 1.3) (z 0.0 1.5))
    :precondition (clear ?o)
    :doc "Grasp o, carry it, release it upright (yaw kept) with the bottom-centre of its box at (x, y, z), and let it settle.")

  (:skill push
    :object (?o - movable)
    :parameters ((dx -0.2 0.2) (dy -0.2 0.2))
    :precondition (clear ?o)
    :doc "Touch o with a pusher on the side opposite to (dx, dy), at half o's height, and move so that o's centre would move by (dx, dy) if it slid without turning.")
)
