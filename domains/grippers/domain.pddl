;; Grippers (multi-robot Gripper), written for DUPLEX.
;;
;; Robots move between rooms and carry objects (the balls), one in each gripper. The names, arities
;; and argument types follow the IPC "gripper-strips" formulation, so its problems parse against
;; this domain once their (:domain ...) is renamed. As there, the carried things are of the root
;; type `object`, and (free ?r ?g) also says which robot a gripper belongs to: a gripper is only
;; ever free on, or carrying for, its own robot.
(define (domain grippers)
  (:requirements :strips :typing)
  (:types room robot gripper - object)

  (:predicates
    (at-robby ?r - robot ?x - room)                 ; robot ?r is in room ?x
    (at ?o - object ?x - room)                      ; object ?o lies in room ?x
    (free ?r - robot ?g - gripper)                  ; gripper ?g of robot ?r holds nothing
    (carry ?r - robot ?o - object ?g - gripper))    ; robot ?r holds ?o in its gripper ?g

  ;; Drive a robot from one room to another (no connectivity: every room reaches every room).
  (:action move
    :parameters (?r - robot ?from ?to - room)
    :precondition (at-robby ?r ?from)
    :effect (and (at-robby ?r ?to) (not (at-robby ?r ?from))))

  ;; Grasp an object lying in the robot's room with one of its free grippers.
  (:action pick
    :parameters (?r - robot ?o - object ?x - room ?g - gripper)
    :precondition (and (at-robby ?r ?x) (at ?o ?x) (free ?r ?g))
    :effect (and (carry ?r ?o ?g)
                 (not (at ?o ?x)) (not (free ?r ?g))))

  ;; Release a carried object into the robot's room; the gripper is free again.
  (:action drop
    :parameters (?r - robot ?o - object ?x - room ?g - gripper)
    :precondition (and (at-robby ?r ?x) (carry ?r ?o ?g))
    :effect (and (at ?o ?x) (free ?r ?g)
                 (not (carry ?r ?o ?g)))))
