;; Tyreworld: change flat tyres for intact ones, using tools kept in the boot.
;;
;; Written for DUPLEX. Vocabulary follows Stuart Russell's classic tyreworld as used by
;; the LLM+P benchmark, so that its problems load unchanged; the text is our own. The
;; three tools are domain constants here (the benchmark's own domain uses them without
;; declaring them); problems must therefore not declare wrench, jack or pump again.
;;
;; The predicates are untyped, as in the original; the actions type their parameters.
;; Paired predicates (on-ground / not-on-ground, inflated / not-inflated, fastened /
;; unfastened, open / closed) are kept in step by the actions. A nut is "loose" or
;; "tight" on a hub while it sits there; undoing it takes it into the hand.

(define (domain tyreworld)
  (:requirements :strips :typing)

  (:types
    obj container hub - object
    tool wheel nut - obj)

  (:constants wrench jack pump - tool)

  (:predicates
    (open ?thing)
    (closed ?thing)
    (have ?thing)
    (in ?thing ?holder)
    (loose ?thing ?place)
    (tight ?thing ?place)
    (unlocked ?thing)
    (on-ground ?thing)
    (not-on-ground ?thing)
    (inflated ?thing)
    (not-inflated ?thing)
    (fastened ?thing)
    (unfastened ?thing)
    (free ?thing)
    (on ?thing ?place)
    (intact ?thing))

  ;; --- the boot ------------------------------------------------------------------------

  (:action open
    :parameters (?box - container)
    :precondition (and (closed ?box) (unlocked ?box))
    :effect (and (open ?box) (not (closed ?box))))

  (:action close
    :parameters (?box - container)
    :precondition (open ?box)
    :effect (and (closed ?box) (not (open ?box))))

  ;; Take something out of an open container.
  (:action fetch
    :parameters (?item - obj ?box - container)
    :precondition (and (open ?box) (in ?item ?box))
    :effect (and (have ?item) (not (in ?item ?box))))

  ;; Put something held into an open container.
  (:action put-away
    :parameters (?item - obj ?box - container)
    :precondition (and (open ?box) (have ?item))
    :effect (and (in ?item ?box) (not (have ?item))))

  ;; --- nuts on a hub standing on the ground ------------------------------------------

  (:action loosen
    :parameters (?n - nut ?h - hub)
    :precondition (and (have wrench) (on-ground ?h) (tight ?n ?h))
    :effect (and (loose ?n ?h) (not (tight ?n ?h))))

  (:action tighten
    :parameters (?n - nut ?h - hub)
    :precondition (and (have wrench) (on-ground ?h) (loose ?n ?h))
    :effect (and (tight ?n ?h) (not (loose ?n ?h))))

  ;; --- the jack: lifting a hub leaves the jack under it ---------------------------------

  (:action jack-up
    :parameters (?h - hub)
    :precondition (and (have jack) (on-ground ?h))
    :effect (and (not-on-ground ?h)
                 (not (on-ground ?h))
                 (not (have jack))))

  (:action jack-down
    :parameters (?h - hub)
    :precondition (not-on-ground ?h)
    :effect (and (on-ground ?h)
                 (have jack)
                 (not (not-on-ground ?h))))

  ;; --- nuts and wheels on a raised hub --------------------------------------------------

  ;; Unscrew a loose nut completely; the hub is then unfastened.
  (:action undo
    :parameters (?n - nut ?h - hub)
    :precondition (and (have wrench) (not-on-ground ?h) (fastened ?h) (loose ?n ?h))
    :effect (and (have ?n)
                 (unfastened ?h)
                 (not (fastened ?h))
                 (not (loose ?n ?h))))

  ;; Screw a held nut onto an unfastened hub; it sits there loose.
  (:action do-up
    :parameters (?n - nut ?h - hub)
    :precondition (and (have wrench) (not-on-ground ?h) (unfastened ?h) (have ?n))
    :effect (and (loose ?n ?h)
                 (fastened ?h)
                 (not (unfastened ?h))
                 (not (have ?n))))

  (:action remove-wheel
    :parameters (?w - wheel ?h - hub)
    :precondition (and (not-on-ground ?h) (unfastened ?h) (on ?w ?h))
    :effect (and (have ?w) (free ?h) (not (on ?w ?h))))

  (:action put-on-wheel
    :parameters (?w - wheel ?h - hub)
    :precondition (and (not-on-ground ?h) (unfastened ?h) (free ?h) (have ?w))
    :effect (and (on ?w ?h) (not (free ?h)) (not (have ?w))))

  ;; Pump up an intact, deflated wheel.
  (:action inflate
    :parameters (?w - wheel)
    :precondition (and (have pump) (intact ?w) (not-inflated ?w))
    :effect (and (inflated ?w) (not (not-inflated ?w)))))
