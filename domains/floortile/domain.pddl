;; Floortile: robots paint a grid of floor tiles in a given pattern.
;;
;; Written for DUPLEX. Vocabulary and action costs follow the IPC 2011 floor-tile
;; formulation so that benchmark problems load unchanged; the text is our own.
;;
;; Grid relations read "first argument is <direction> of the second": (up ?a ?b) says
;; tile ?a lies directly above tile ?b. The movement actions reuse the relation names
;; (`up`, `down`, `right`, `left`) as the benchmark does; PDDL keeps actions and
;; predicates in separate name spaces, so this is legal.
;;
;; A robot can only paint the tile directly above or below it, never the tile it stands
;; on, and no robot may enter a painted (no longer clear) tile.

(define (domain floortile)
  (:requirements :typing :action-costs)

  (:types robot tile color - object)

  (:predicates
    (robot-at ?bot - robot ?cell - tile)
    ;; grid neighbourhood, static
    (up ?cell ?ref - tile)
    (down ?cell ?ref - tile)
    (right ?cell ?ref - tile)
    (left ?cell ?ref - tile)
    ;; a tile is clear while it is unpainted and nobody stands on it
    (clear ?cell - tile)
    (painted ?cell - tile ?paint - color)
    ;; the colour currently loaded in a robot's spray gun
    (robot-has ?bot - robot ?paint - color)
    (available-color ?paint - color)
    ;; kept for compatibility with the IPC vocabulary; no action uses it
    (free-color ?bot - robot))

  (:functions (total-cost) - number)

  ;; Reload the spray gun with another available colour.
  (:action change-color
    :parameters (?bot - robot ?old ?new - color)
    :precondition (and (robot-has ?bot ?old) (available-color ?new))
    :effect (and (robot-has ?bot ?new)
                 (not (robot-has ?bot ?old))
                 (increase (total-cost) 5)))

  ;; Paint the clear tile directly above the robot.
  (:action paint-up
    :parameters (?bot - robot ?target ?here - tile ?paint - color)
    :precondition (and (robot-at ?bot ?here)
                       (robot-has ?bot ?paint)
                       (up ?target ?here)
                       (clear ?target))
    :effect (and (painted ?target ?paint)
                 (not (clear ?target))
                 (increase (total-cost) 2)))

  ;; Paint the clear tile directly below the robot.
  (:action paint-down
    :parameters (?bot - robot ?target ?here - tile ?paint - color)
    :precondition (and (robot-at ?bot ?here)
                       (robot-has ?bot ?paint)
                       (down ?target ?here)
                       (clear ?target))
    :effect (and (painted ?target ?paint)
                 (not (clear ?target))
                 (increase (total-cost) 2)))

  ;; Moves: step onto a clear neighbouring tile; the tile left behind becomes clear.
  ;; Moving up is the expensive direction, as in the IPC formulation.
  (:action up
    :parameters (?bot - robot ?here ?there - tile)
    :precondition (and (robot-at ?bot ?here) (up ?there ?here) (clear ?there))
    :effect (and (robot-at ?bot ?there)
                 (not (robot-at ?bot ?here))
                 (clear ?here)
                 (not (clear ?there))
                 (increase (total-cost) 3)))

  (:action down
    :parameters (?bot - robot ?here ?there - tile)
    :precondition (and (robot-at ?bot ?here) (down ?there ?here) (clear ?there))
    :effect (and (robot-at ?bot ?there)
                 (not (robot-at ?bot ?here))
                 (clear ?here)
                 (not (clear ?there))
                 (increase (total-cost) 1)))

  (:action right
    :parameters (?bot - robot ?here ?there - tile)
    :precondition (and (robot-at ?bot ?here) (right ?there ?here) (clear ?there))
    :effect (and (robot-at ?bot ?there)
                 (not (robot-at ?bot ?here))
                 (clear ?here)
                 (not (clear ?there))
                 (increase (total-cost) 1)))

  (:action left
    :parameters (?bot - robot ?here ?there - tile)
    :precondition (and (robot-at ?bot ?here) (left ?there ?here) (clear ?there))
    :effect (and (robot-at ?bot ?there)
                 (not (robot-at ?bot ?here))
                 (clear ?here)
                 (not (clear ?there))
                 (increase (total-cost) 1))))
