;; Termes: a robot builds towers of blocks on a grid, inspired by termite-like robots.
;;
;; Written for DUPLEX. Vocabulary follows the IPC 2018 termes formulation so that
;; benchmark problems load unchanged (they spell the static predicates in upper case;
;; PDDL names are case-insensitive); the text is our own.
;;
;; Heights are objects of type numb ordered by (succ ?higher ?lower): ?higher is one
;; block taller than ?lower. The robot climbs at most one block up or down per step and
;; carries at most one block. Blocks come from, and go back to, the depot, where nothing
;; can be built.

(define (domain termes)
  (:requirements :typing :negative-preconditions)

  (:types numb position - object)

  (:predicates
    (height ?cell - position ?level - numb)
    (at ?cell - position)
    (has-block)
    ;; static facts
    (succ ?higher ?lower - numb)
    (neighbor ?cell ?adjacent - position)
    (is-depot ?cell - position))

  ;; Step to a neighbouring position of the same height.
  (:action move
    :parameters (?here ?there - position ?level - numb)
    :precondition (and (at ?here)
                       (neighbor ?here ?there)
                       (height ?here ?level)
                       (height ?there ?level))
    :effect (and (at ?there) (not (at ?here))))

  ;; Climb onto a neighbouring position one block higher.
  (:action move-up
    :parameters (?here - position ?low - numb ?there - position ?high - numb)
    :precondition (and (at ?here)
                       (neighbor ?here ?there)
                       (height ?here ?low)
                       (height ?there ?high)
                       (succ ?high ?low))
    :effect (and (at ?there) (not (at ?here))))

  ;; Climb down onto a neighbouring position one block lower.
  (:action move-down
    :parameters (?here - position ?high - numb ?there - position ?low - numb)
    :precondition (and (at ?here)
                       (neighbor ?here ?there)
                       (height ?here ?high)
                       (height ?there ?low)
                       (succ ?high ?low))
    :effect (and (at ?there) (not (at ?here))))

  ;; Put the carried block on a neighbouring non-depot position as tall as the robot's.
  (:action place-block
    :parameters (?here ?spot - position ?old ?new - numb)
    :precondition (and (at ?here)
                       (neighbor ?here ?spot)
                       (height ?here ?old)
                       (height ?spot ?old)
                       (succ ?new ?old)
                       (has-block)
                       (not (is-depot ?spot)))
    :effect (and (height ?spot ?new)
                 (not (height ?spot ?old))
                 (not (has-block))))

  ;; Take the top block off a neighbouring position one block taller than the robot's.
  (:action remove-block
    :parameters (?here ?spot - position ?old ?new - numb)
    :precondition (and (at ?here)
                       (neighbor ?here ?spot)
                       (height ?here ?new)
                       (height ?spot ?old)
                       (succ ?old ?new)
                       (not (has-block)))
    :effect (and (height ?spot ?new)
                 (not (height ?spot ?old))
                 (has-block)))

  ;; Take a fresh block at the depot.
  (:action create-block
    :parameters (?cell - position)
    :precondition (and (at ?cell) (is-depot ?cell) (not (has-block)))
    :effect (has-block))

  ;; Hand the carried block back at the depot.
  (:action destroy-block
    :parameters (?cell - position)
    :precondition (and (at ?cell) (is-depot ?cell) (has-block))
    :effect (not (has-block))))
