;; Dining: a one-handed household robot sets the dining table.
;;
;; Written for DUPLEX. Vocabulary (names, arities, argument types) follows the DELTA household
;; "dining" domain so that its benchmark problems load unchanged; the text is our own.
;;
;; Model in brief:
;;  - the robot is in exactly one room and walks between neighbouring rooms;
;;  - an item is in one room, in the robot's hand, or on an item (the table) once placed;
;;  - the robot carries one item at a time; it may only take items that can be picked up
;;    and that it can reach;
;;  - placing a carried item on the dining table needs the table in the robot's room, and
;;    the placed item stays on the table for good.
;;
;; Effects never re-assert a precondition (e.g. "the robot is still in the room" after a
;; pick): such no-op adds hide from Fast Downward that the robot is in one room at a time,
;; and the planner then searches a much larger space.

(define (domain dining)
  (:requirements :strips :typing :negative-preconditions)

  (:types agent room item)

  (:predicates
    ;; the map: rooms the robot can walk between directly (one direction per fact)
    (neighbor ?from - room ?to - room)
    ;; where the robot and the items are
    (agent_at ?a - agent ?r - room)
    (item_at ?i - item ?r - room)
    (item_on ?top - item ?base - item)
    ;; static properties of items
    (item_pickable ?i - item)
    (item_accessible ?i - item)
    (item_is_dining_table ?i - item)
    ;; the robot's hand
    (agent_loaded ?a - agent)
    (agent_has_item ?a - agent ?i - item))

  ;; Walk into a neighbouring room.
  (:action goto
    :parameters (?a - agent ?r1 - room ?r2 - room)
    :precondition (and (agent_at ?a ?r1) (neighbor ?r1 ?r2))
    :effect (and (not (agent_at ?a ?r1)) (agent_at ?a ?r2)))

  ;; Take an item lying in the robot's room into the empty hand.
  (:action pick
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (agent_at ?a ?r) (item_at ?i ?r)
                       (item_pickable ?i) (item_accessible ?i)
                       (not (agent_loaded ?a)) (not (agent_has_item ?a ?i)))
    :effect (and (not (item_at ?i ?r)) (agent_loaded ?a) (agent_has_item ?a ?i)))

  ;; Put the carried item down in the robot's room.
  (:action drop
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (agent_at ?a ?r) (agent_loaded ?a) (agent_has_item ?a ?i)
                       (item_pickable ?i) (item_accessible ?i)
                       (not (item_at ?i ?r)))
    :effect (and (item_at ?i ?r) (not (agent_loaded ?a)) (not (agent_has_item ?a ?i))))

  ;; Set the carried item ?i1 on the dining table ?i2 standing in the robot's room.
  (:action place_on
    :parameters (?a - agent ?i1 - item ?i2 - item ?r - room)
    :precondition (and (agent_at ?a ?r) (item_at ?i2 ?r) (item_is_dining_table ?i2)
                       (agent_loaded ?a) (agent_has_item ?a ?i1)
                       (item_pickable ?i1) (item_accessible ?i1))
    :effect (and (item_on ?i1 ?i2) (not (agent_loaded ?a)) (not (agent_has_item ?a ?i1)))))
