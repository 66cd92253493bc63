; A porter robot with several hands carries parcels between rooms.
; Written for the ltl2pddl tests: untyped STRIPS where unary predicates (room, parcel,
; hand) play the part of types, and an operator with three parameters.
(define (domain porter)
  (:requirements :strips)
  (:predicates
    (room ?r) (parcel ?p) (hand ?h)
    (robot-in ?r)
    (lies-in ?p ?r)
    (empty ?h)
    (holds ?h ?p))

  (:action go
    :parameters (?from ?to)
    :precondition (and (room ?from) (room ?to) (robot-in ?from))
    :effect (and (robot-in ?to) (not (robot-in ?from))))

  (:action pick
    :parameters (?p ?r ?h)
    :precondition (and (parcel ?p) (room ?r) (hand ?h)
                       (lies-in ?p ?r) (robot-in ?r) (empty ?h))
    :effect (and (holds ?h ?p) (not (lies-in ?p ?r)) (not (empty ?h))))

  (:action drop
    :parameters (?p ?r ?h)
    :precondition (and (parcel ?p) (room ?r) (hand ?h) (holds ?h ?p) (robot-in ?r))
    :effect (and (lies-in ?p ?r) (empty ?h) (not (holds ?h ?p)))))
