; A robot walks a corridor of cells; some passages are doors, locked until it brings
; their key. Written for the ltl2pddl tests: the one domain here where a plan that
; ignores a negative precondition is wrong in a way random walks rarely show. Passing a
; door needs (not (locked ?k)), a literal the cluster-and-intersect baseline cannot
; learn (it keeps positive literals only), so its plans walk through locked doors while
; its held-out accuracy stays high.
(define (domain doors)
  (:requirements :strips :typing :negative-preconditions)
  (:types cell key)
  (:predicates
    (at ?c - cell)
    (link ?from ?to - cell)
    (door ?from ?to - cell ?k - key)
    (locked ?k - key)
    (key-at ?k - key ?c - cell)
    (carries ?k - key))

  (:action walk
    :parameters (?from ?to - cell)
    :precondition (and (at ?from) (link ?from ?to))
    :effect (and (at ?to) (not (at ?from))))

  (:action pass
    :parameters (?from ?to - cell ?k - key)
    :precondition (and (at ?from) (door ?from ?to ?k) (not (locked ?k)))
    :effect (and (at ?to) (not (at ?from))))

  (:action take
    :parameters (?k - key ?c - cell)
    :precondition (and (at ?c) (key-at ?k ?c))
    :effect (and (carries ?k) (not (key-at ?k ?c))))

  (:action unlock
    :parameters (?k - key ?from ?to - cell)
    :precondition (and (at ?from) (door ?from ?to ?k) (carries ?k) (locked ?k))
    :effect (not (locked ?k))))
