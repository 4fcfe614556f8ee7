;; Storage: hoists move crates from containers into depots.
;;
;; Written for DUPLEX. Vocabulary follows the IPC 2006 "Storage-Propositional"
;; formulation so that benchmark problems load unchanged; the text is our own.
;;
;; Places (containers and depots) are divided into store areas. A store area holds at
;; most one thing: a crate or a hoist; `clear` says it holds neither. Hoists drive between
;; connected store areas, or out to a transit area (the load area) that links containers
;; and depots. A hoist lifts a crate from, or drops it onto, a store area next to the
;; area the hoist is in; the crate then counts as in the place of that store area.

(define (domain storage)
  (:requirements :typing)

  (:types
    hoist surface place - object
    area crate - surface
    container depot - place
    storearea transitarea - area)

  (:predicates
    (clear ?spot - storearea)
    ;; store areas and crates both belong to a place
    (in ?thing - (either storearea crate) ?where - place)
    (available ?lifter - hoist)
    (lifting ?lifter - hoist ?load - crate)
    (at ?lifter - hoist ?zone - area)
    (on ?load - crate ?spot - storearea)
    (connected ?zone ?other - area)
    ;; kept for compatibility with the IPC vocabulary; no action uses it
    (compatible ?load ?other - crate))

  ;; Pick up the crate on a store area next to the hoist.
  (:action lift
    :parameters (?lifter - hoist ?load - crate ?spot - storearea ?zone - area ?where - place)
    :precondition (and (at ?lifter ?zone)
                       (connected ?spot ?zone)
                       (available ?lifter)
                       (on ?load ?spot)
                       (in ?spot ?where))
    :effect (and (lifting ?lifter ?load)
                 (clear ?spot)
                 (not (available ?lifter))
                 (not (on ?load ?spot))
                 (not (in ?load ?where))))

  ;; Set the lifted crate down on a clear store area next to the hoist.
  (:action drop
    :parameters (?lifter - hoist ?load - crate ?spot - storearea ?zone - area ?where - place)
    :precondition (and (at ?lifter ?zone)
                       (connected ?spot ?zone)
                       (lifting ?lifter ?load)
                       (clear ?spot)
                       (in ?spot ?where))
    :effect (and (available ?lifter)
                 (on ?load ?spot)
                 (in ?load ?where)
                 (not (lifting ?lifter ?load))
                 (not (clear ?spot))))

  ;; Drive between two connected store areas.
  (:action move
    :parameters (?lifter - hoist ?src ?dst - storearea)
    :precondition (and (at ?lifter ?src) (connected ?src ?dst) (clear ?dst))
    :effect (and (at ?lifter ?dst)
                 (clear ?src)
                 (not (at ?lifter ?src))
                 (not (clear ?dst))))

  ;; Drive from a store area out to a transit area (which has room for any number).
  (:action go-out
    :parameters (?lifter - hoist ?src - storearea ?dst - transitarea)
    :precondition (and (at ?lifter ?src) (connected ?src ?dst))
    :effect (and (at ?lifter ?dst)
                 (clear ?src)
                 (not (at ?lifter ?src))))

  ;; Drive from a transit area into a clear store area.
  (:action go-in
    :parameters (?lifter - hoist ?src - transitarea ?dst - storearea)
    :precondition (and (at ?lifter ?src) (connected ?src ?dst) (clear ?dst))
    :effect (and (at ?lifter ?dst)
                 (not (at ?lifter ?src))
                 (not (clear ?dst)))))
