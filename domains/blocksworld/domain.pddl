;; Blocksworld, four-operator version, written for DUPLEX.
;;
;; One arm moves blocks between a table of unbounded size and towers of blocks. The names and
;; arities follow the IPC "4ops" formulation (predicates on, on-table, clear, holding, arm-empty;
;; actions pickup, putdown, stack, unstack), so its problems parse against this domain once their
;; (:domain ...) is renamed. Untyped on purpose: those problems declare untyped objects.
(define (domain blocksworld)
  (:requirements :strips)

  (:predicates
    (on ?top ?bottom)   ; ?top rests directly on ?bottom
    (on-table ?b)       ; ?b rests on the table
    (clear ?b)          ; no block rests on ?b and the arm does not hold it
    (holding ?b)        ; the arm holds ?b
    (arm-empty))        ; the arm holds nothing

  ;; Lift a clear block from the table with the empty arm.
  (:action pickup
    :parameters (?b)
    :precondition (and (arm-empty) (on-table ?b) (clear ?b))
    :effect (and (holding ?b)
                 (not (arm-empty)) (not (on-table ?b)) (not (clear ?b))))

  ;; Set the held block on the table; it is clear afterwards.
  (:action putdown
    :parameters (?b)
    :precondition (holding ?b)
    :effect (and (on-table ?b) (clear ?b) (arm-empty)
                 (not (holding ?b))))

  ;; Set the held block on a clear block, which stops being clear.
  (:action stack
    :parameters (?b ?below)
    :precondition (and (holding ?b) (clear ?below))
    :effect (and (on ?b ?below) (clear ?b) (arm-empty)
                 (not (holding ?b)) (not (clear ?below))))

  ;; Lift a clear block off the block beneath it, which becomes clear.
  (:action unstack
    :parameters (?b ?below)
    :precondition (and (arm-empty) (on ?b ?below) (clear ?b))
    :effect (and (holding ?b) (clear ?below)
                 (not (arm-empty)) (not (on ?b ?below)) (not (clear ?b)))))
