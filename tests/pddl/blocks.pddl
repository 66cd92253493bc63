; Blocks stacked on a table and moved one at a time by a single hand.
; Written for the ltl2pddl tests: untyped STRIPS with a predicate of arity 0 (hand-empty).
(define (domain tower)
  (:requirements :strips)
  (:predicates
    (on ?top ?below)
    (on-table ?b)
    (free ?b)          ; nothing stands on ?b and the hand does not hold it
    (hand-empty)
    (in-hand ?b))

  (:action grab
    :parameters (?b)
    :precondition (and (free ?b) (on-table ?b) (hand-empty))
    :effect (and (in-hand ?b) (not (on-table ?b)) (not (free ?b)) (not (hand-empty))))

  (:action lay-down
    :parameters (?b)
    :precondition (in-hand ?b)
    :effect (and (on-table ?b) (free ?b) (hand-empty) (not (in-hand ?b))))

  (:action put-on
    :parameters (?b ?target)
    :precondition (and (in-hand ?b) (free ?target))
    :effect (and (on ?b ?target) (free ?b) (hand-empty)
                 (not (in-hand ?b)) (not (free ?target))))

  (:action take-off
    :parameters (?b ?below)
    :precondition (and (on ?b ?below) (free ?b) (hand-empty))
    :effect (and (in-hand ?b) (free ?below)
                 (not (on ?b ?below)) (not (free ?b)) (not (hand-empty)))))
