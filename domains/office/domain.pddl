;; Office: a one-handed household robot gathers furniture and containers into a home office.
;;
;; Written for DUPLEX. Vocabulary (names, arities, argument types) follows the DELTA household
;; "office" domain so that its benchmark problems load unchanged; the text is our own.
;;
;; Model in brief:
;;  - the robot is in exactly one room and walks between neighbouring rooms;
;;  - an item is in one room, in the robot's hand, or inside a container (a loadable item
;;    such as a shelf or a locker); the robot carries one item at a time;
;;  - ordinary items are carried with pick and drop; a container is carried with
;;    pick_loadable and drop_loadable, and only while it is empty;
;;  - a container in the robot's room takes in one carried item (load), which makes it
;;    non-empty; unloading puts its content on the floor of that room and empties it.
;;
;; Effects never re-assert a precondition (e.g. "the robot is still in the room" after a
;; pick): such no-op adds hide from Fast Downward that the robot is in one room at a time,
;; and the planner then searches a much larger space.

(define (domain office)
  (:requirements :strips :typing :negative-preconditions)

  (:types agent room item)

  (:predicates
    ;; where the robot and the items are
    (agent_at ?a - agent ?r - room)
    (item_at ?i - item ?r - room)
    (item_in ?content - item ?container - item)
    ;; static properties of items
    (item_pickable ?i - item)
    (item_loadable ?i - item)
    (item_accessible ?i - item)
    ;; whether a container holds nothing
    (item_empty ?i - item)
    ;; the map: rooms the robot can walk between directly (one direction per fact)
    (neighbor ?from - room ?to - room)
    ;; the robot's hand
    (agent_loaded ?a - agent)
    (agent_has_item ?a - agent ?i - item))

  ;; Walk into a neighbouring room.
  (:action goto
    :parameters (?a - agent ?r1 - room ?r2 - room)
    :precondition (and (agent_at ?a ?r1) (neighbor ?r1 ?r2))
    :effect (and (not (agent_at ?a ?r1)) (agent_at ?a ?r2)))

  ;; Take an ordinary item lying in the robot's room into the empty hand.
  (:action pick
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (agent_at ?a ?r) (item_at ?i ?r) (item_pickable ?i)
                       (not (agent_loaded ?a)) (not (agent_has_item ?a ?i)))
    :effect (and (not (item_at ?i ?r)) (agent_loaded ?a) (agent_has_item ?a ?i)))

  ;; Put the carried ordinary item down in the robot's room.
  (:action drop
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (agent_at ?a ?r) (agent_loaded ?a) (agent_has_item ?a ?i)
                       (item_pickable ?i) (not (item_at ?i ?r)))
    :effect (and (item_at ?i ?r) (not (agent_loaded ?a)) (not (agent_has_item ?a ?i))))

  ;; Take an empty container lying in the robot's room into the empty hand.
  (:action pick_loadable
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (agent_at ?a ?r) (item_at ?i ?r) (item_loadable ?i) (item_empty ?i)
                       (not (agent_loaded ?a)) (not (agent_has_item ?a ?i)))
    :effect (and (not (item_at ?i ?r)) (agent_loaded ?a) (agent_has_item ?a ?i)))

  ;; Put the carried empty container down in the robot's room.
  (:action drop_loadable
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (agent_at ?a ?r) (agent_loaded ?a) (agent_has_item ?a ?i)
                       (item_loadable ?i) (item_empty ?i) (not (item_at ?i ?r)))
    :effect (and (item_at ?i ?r) (not (agent_loaded ?a)) (not (agent_has_item ?a ?i))))

  ;; Put the carried item ?i2 into the empty container ?i1 standing in the robot's room.
  (:action load
    :parameters (?a - agent ?i1 - item ?i2 - item ?r - room)
    :precondition (and (agent_at ?a ?r) (item_at ?i1 ?r) (item_loadable ?i1) (item_empty ?i1)
                       (agent_loaded ?a) (agent_has_item ?a ?i2) (item_pickable ?i2)
                       (not (item_in ?i2 ?i1)))
    :effect (and (item_in ?i2 ?i1) (not (item_empty ?i1))
                 (not (agent_loaded ?a)) (not (agent_has_item ?a ?i2))))

  ;; Take the content ?i2 out of the container ?i1 standing in the robot's room and set it
  ;; on the floor there; the container is empty again. The hand stays empty.
  (:action unload
    :parameters (?a - agent ?i1 - item ?i2 - item ?r - room)
    :precondition (and (agent_at ?a ?r) (item_at ?i1 ?r) (item_loadable ?i1)
                       (item_in ?i2 ?i1) (item_pickable ?i2) (not (item_empty ?i1))
                       (not (agent_loaded ?a)) (not (agent_has_item ?a ?i2))
                       (not (item_at ?i2 ?r)))
    :effect (and (item_at ?i2 ?r) (not (item_in ?i2 ?i1)) (item_empty ?i1))))
