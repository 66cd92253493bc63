; A briefcase carries whatever is packed into it between places.
; Written for the ltl2pddl tests: the ADL that classical planners accept, each feature used
; where the story needs it rather than for its own sake:
;  - typing with a hierarchy: a key is an item, items and the bag are things that are
;    somewhere;
;  - the briefcase and home are domain constants (there is one of each, named in actions);
;  - moving the briefcase moves whatever is in it: a universally quantified conditional
;    effect (forall ... (when (in ?i) ...)), so what an action changes depends on the state;
;  - packing needs the item loose, and packing or unpacking needs the briefcase unlocked:
;    negative preconditions;
;  - a locked briefcase opens with a key lying beside it (an existential precondition: a
;    key packed inside does not count) or at home, where the spare key is kept (a
;    disjunction);
;  - it may only be locked with no key inside (a universal precondition);
;  - it travels directly between any two distinct places (equality), which costs their
;    distance (a static cost function); handling costs 1 (:action-costs).
; Fast Downward's LM-cut takes neither the axioms its translator makes of the universal
; precondition nor conditional effects: compile both away with UP first (see
; tests/test_pddl_oracle.py); SymK takes the domain as it is.
(define (domain briefcase)
  (:requirements :typing :negative-preconditions :disjunctive-preconditions
                 :existential-preconditions :universal-preconditions
                 :equality :conditional-effects :action-costs)
  (:types
    place thing - object
    item bag - thing
    key - item)
  (:constants
    home - place
    briefcase - bag)
  (:predicates
    (at ?t - thing ?p - place)
    (in ?i - item)            ; ?i is packed in the briefcase
    (locked))
  (:functions
    (distance ?from ?to - place) - number
    (total-cost) - number)

  (:action move
    :parameters (?from ?to - place)
    :precondition (and (at briefcase ?from) (not (= ?from ?to)))
    :effect (and (at briefcase ?to) (not (at briefcase ?from))
                 (forall (?i - item)
                   (when (in ?i) (and (at ?i ?to) (not (at ?i ?from)))))
                 (increase (total-cost) (distance ?from ?to))))

  (:action pack
    :parameters (?i - item ?p - place)
    :precondition (and (at ?i ?p) (at briefcase ?p) (not (in ?i)) (not (locked)))
    :effect (and (in ?i) (increase (total-cost) 1)))

  (:action unpack
    :parameters (?i - item)
    :precondition (and (in ?i) (not (locked)))
    :effect (and (not (in ?i)) (increase (total-cost) 1)))

  (:action lock
    :parameters ()
    :precondition (and (not (locked)) (forall (?k - key) (not (in ?k))))
    :effect (and (locked) (increase (total-cost) 1)))

  (:action unlock
    :parameters (?p - place)
    :precondition (and (locked) (at briefcase ?p)
                       (or (at briefcase home)
                           (exists (?k - key) (and (at ?k ?p) (not (in ?k))))))
    :effect (and (not (locked)) (increase (total-cost) 1))))
