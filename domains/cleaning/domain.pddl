;; Cleaning: a one-handed household robot throws rubbish away, mops floors and recharges.
;;
;; Written for DUPLEX. Vocabulary (names, arities, argument types) follows the DELTA household
;; "clean" domain so that its benchmark problems load unchanged; the text is our own. Our id
;; is "cleaning"; "clean" is an alias.
;;
;; Model in brief:
;;  - the robot is in exactly one room and walks between neighbouring rooms;
;;  - an item is in one room, in the robot's hand, or gone once thrown away; the robot
;;    carries one item at a time and may only take items that can be picked up and that it
;;    can reach;
;;  - rubbish is thrown away into a rubbish bin in the robot's room;
;;  - a clean mop held by the robot mops the floor of the room it is in and gets dirty; it
;;    is rinsed in a sink in the robot's room and is left there, clean;
;;  - throwing away, mopping and rinsing use up the battery's full charge; the robot charges
;;    at a robot hub in its room, with its hand empty.
;;
;; Effects never re-assert a precondition (e.g. "the robot is still in the room" after a
;; pick): such no-op adds hide from Fast Downward that the robot is in one room at a time,
;; and the planner then searches a much larger space.

(define (domain cleaning)
  (:requirements :strips :typing :negative-preconditions)

  (:types agent room item)

  (:predicates
    ;; where the robot and the items are
    (agent_at ?a - agent ?r - room)
    (item_at ?i - item ?r - room)
    ;; static properties of items
    (item_pickable ?i - item)
    (item_accessible ?i - item)
    ;; the map: rooms the robot can walk between directly (one direction per fact)
    (neighbor ?from - room ?to - room)
    ;; the robot's hand
    (agent_loaded ?a - agent)
    (agent_has_item ?a - agent ?i - item)
    ;; what kind of household fixture or tool an item is
    (item_is_mop ?i - item)
    (item_is_sink ?i - item)
    (item_is_rubbish_bin ?i - item)
    (item_is_robot_hub ?i - item)
    ;; what cleaning has achieved, and the state of the mop and the battery
    (item_disposed ?i - item)
    (floor_clean ?r - room)
    (mop_clean ?i - item)
    (battery_full ?a - agent))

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

  ;; Throw the carried item ?i1 into the rubbish bin ?i2 in the robot's room.
  (:action dispose
    :parameters (?a - agent ?i1 - item ?i2 - item ?r - room)
    :precondition (and (agent_at ?a ?r) (item_at ?i2 ?r) (item_is_rubbish_bin ?i2)
                       (agent_loaded ?a) (agent_has_item ?a ?i1)
                       (item_pickable ?i1) (item_accessible ?i1)
                       (not (item_disposed ?i1)))
    :effect (and (item_disposed ?i1) (not (agent_loaded ?a)) (not (agent_has_item ?a ?i1))
                 (not (battery_full ?a))))

  ;; Mop the floor of the robot's room with the carried clean mop, which gets dirty.
  (:action mop_floor
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (agent_at ?a ?r) (agent_loaded ?a) (agent_has_item ?a ?i)
                       (item_is_mop ?i) (item_pickable ?i) (item_accessible ?i)
                       (mop_clean ?i) (not (floor_clean ?r)))
    :effect (and (floor_clean ?r) (not (mop_clean ?i)) (not (battery_full ?a))))

  ;; Rinse the carried dirty mop ?i1 in the sink ?i2 of the robot's room; the clean mop is
  ;; left there, out of the hand.
  (:action clean_mop
    :parameters (?a - agent ?i1 - item ?i2 - item ?r - room)
    :precondition (and (agent_at ?a ?r) (item_at ?i2 ?r) (item_is_sink ?i2)
                       (agent_loaded ?a) (agent_has_item ?a ?i1)
                       (item_is_mop ?i1) (item_pickable ?i1) (item_accessible ?i1)
                       (not (mop_clean ?i1)))
    :effect (and (mop_clean ?i1) (item_at ?i1 ?r)
                 (not (agent_loaded ?a)) (not (agent_has_item ?a ?i1))
                 (not (battery_full ?a))))

  ;; Recharge at the robot hub ?i in the robot's room, hand empty.
  (:action charge
    :parameters (?a - agent ?i - item ?r - room)
    :precondition (and (agent_at ?a ?r) (item_at ?i ?r) (item_is_robot_hub ?i)
                       (item_accessible ?i)
                       (not (agent_loaded ?a)) (not (battery_full ?a)))
    :effect (battery_full ?a)))
