; A lift cabin takes people from the floor where they wait to the floor they want.
; Written for the ltl2pddl tests: untyped STRIPS, and a predicate declared with one
; variable name twice, (above ?floor ?floor), which is legal PDDL (declaration names
; carry no meaning) but which unified-planning 1.3's reader cannot load unaided.
(define (domain lift)
  (:requirements :strips)
  (:predicates
    (floor ?f) (person ?p)
    (waits-at ?p ?f)
    (wants ?p ?f)
    (above ?floor ?floor)   ; (above ?a ?b): floor ?b is higher than floor ?a
    (inside ?p)
    (arrived ?p)
    (cabin-at ?f))

  (:action enter
    :parameters (?f ?p)
    :precondition (and (floor ?f) (person ?p) (cabin-at ?f) (waits-at ?p ?f))
    :effect (and (inside ?p) (not (waits-at ?p ?f))))

  (:action leave
    :parameters (?f ?p)
    :precondition (and (floor ?f) (person ?p) (cabin-at ?f) (wants ?p ?f) (inside ?p))
    :effect (and (arrived ?p) (not (inside ?p))))

  (:action rise
    :parameters (?from ?to)
    :precondition (and (floor ?from) (floor ?to) (cabin-at ?from) (above ?from ?to))
    :effect (and (cabin-at ?to) (not (cabin-at ?from))))

  (:action sink
    :parameters (?from ?to)
    :precondition (and (floor ?from) (floor ?to) (cabin-at ?from) (above ?to ?from))
    :effect (and (cabin-at ?to) (not (cabin-at ?from)))))
