;; PC: a one-handed household robot gathers computer parts and assembles a PC.
;;
;; Written for DUPLEX. Vocabulary (names, arities, argument types) follows the DELTA household
;; "pc" domain so that its benchmark problems load unchanged; the text is our own.
;;
;; Model in brief:
;;  - the robot is in exactly one room and walks between neighbouring rooms;
;;  - an item is in one room or in the robot's hand; the robot carries one item at a time
;;    and may only take items that can be picked up and that it can reach;
;;  - a PC is assembled in a room where a mainboard, a CPU, a RAM module, an SSD, a GPU and
;;    a power supply all lie on the floor, with the robot there and its hand empty; the
;;    parts stay where they are.
;;
;; Effects never re-assert a precondition (e.g. "the robot is still in the room" after a
;; pick): such no-op adds hide from Fast Downward that the robot is in one room at a time,
;; and the planner then searches a much larger space.

(define (domain pc)
  (:requirements :strips :typing :negative-preconditions)

  (:types agent room item pc)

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
    ;; what kind of PC part an item is
    (item_is_mainboard ?i - item)
    (item_is_cpu ?i - item)
    (item_is_ram ?i - item)
    (item_is_ssd ?i - item)
    (item_is_gpu ?i - item)
    (item_is_psu ?i - item)
    ;; the result
    (pc_assembled ?p - pc))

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

  ;; Build PC ?p from the six parts ?i1..?i6 (mainboard, CPU, RAM, SSD, GPU, power supply)
  ;; lying in room ?r. A part on the floor is not in the hand, so the hand being empty is
  ;; the only hand condition needed.
  (:action assemble
    :parameters (?a - agent ?r - room ?i1 - item ?i2 - item ?i3 - item ?i4 - item
                 ?i5 - item ?i6 - item ?p - pc)
    :precondition (and (agent_at ?a ?r) (not (agent_loaded ?a)) (not (pc_assembled ?p))
                       (item_is_mainboard ?i1) (item_at ?i1 ?r)
                       (item_accessible ?i1) (item_pickable ?i1)
                       (item_is_cpu ?i2) (item_at ?i2 ?r)
                       (item_accessible ?i2) (item_pickable ?i2)
                       (item_is_ram ?i3) (item_at ?i3 ?r)
                       (item_accessible ?i3) (item_pickable ?i3)
                       (item_is_ssd ?i4) (item_at ?i4 ?r)
                       (item_accessible ?i4) (item_pickable ?i4)
                       (item_is_gpu ?i5) (item_at ?i5 ?r)
                       (item_accessible ?i5) (item_pickable ?i5)
                       (item_is_psu ?i6) (item_at ?i6 ?r)
                       (item_accessible ?i6) (item_pickable ?i6))
    :effect (pc_assembled ?p)))
