;; Visitall, written for DUPLEX.
;;
;; A robot walks over a grid of places along their connections and must have visited a set of
;; places. The names, arities and argument types follow the IPC "grid-visit-all" formulation, so its
;; problems parse against this domain once their (:domain ...) is renamed. A connection is one
;; directed fact; grids list both directions.
(define (domain visitall)
  (:requirements :typing)
  (:types place)

  (:predicates
    (connected ?from ?to - place)   ; the robot can step from ?from to ?to
    (at-robot ?p - place)           ; the robot stands on ?p
    (visited ?p - place))           ; the robot has stood on ?p at some time

  ;; Step to a connected place; arriving there counts as visiting it.
  (:action move
    :parameters (?from ?to - place)
    :precondition (and (at-robot ?from) (connected ?from ?to))
    :effect (and (at-robot ?to) (visited ?to) (not (at-robot ?from)))))
