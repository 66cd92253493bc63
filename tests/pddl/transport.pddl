; Trucks carry cargo along roads and unload it at depots.
; Written for the ltl2pddl tests: a two-level type hierarchy (a depot is a place, a truck
; is a vehicle), operator parameters of a subtype (drive takes a truck, unload a depot),
; a negative precondition (a vehicle carries one cargo at a time) and a domain constant
; (the hub), which problems use in their initial state and goals.
(define (domain transport)
  (:requirements :strips :typing :negative-preconditions)
  (:types
    place vehicle cargo - object
    depot - place
    truck - vehicle)
  (:constants hub - depot)
  (:predicates
    (road ?from ?to - place)
    (parked ?v - vehicle ?p - place)
    (stored ?c - cargo ?p - place)
    (aboard ?c - cargo ?v - vehicle)
    (full ?v - vehicle))

  (:action drive
    :parameters (?t - truck ?from ?to - place)
    :precondition (and (parked ?t ?from) (road ?from ?to))
    :effect (and (parked ?t ?to) (not (parked ?t ?from))))

  (:action load
    :parameters (?c - cargo ?v - vehicle ?p - place)
    :precondition (and (parked ?v ?p) (stored ?c ?p) (not (full ?v)))
    :effect (and (aboard ?c ?v) (full ?v) (not (stored ?c ?p))))

  (:action unload
    :parameters (?c - cargo ?v - vehicle ?d - depot)
    :precondition (and (parked ?v ?d) (aboard ?c ?v))
    :effect (and (stored ?c ?d) (not (aboard ?c ?v)) (not (full ?v)))))
